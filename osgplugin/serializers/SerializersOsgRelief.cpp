// osgdb_serializers_osgrelief: what osgDB loads for the osgRelief:: classes of an .osgt/.osgb when
// the program itself does not link libosgRelief (stock osgviewer, osgconv). Linking the library
// is the whole job: its wrappers register when it loads.
#include <osgRelief/Version>

extern "C" OSGRELIEF_EXPORT const char* osgdb_serializers_osgrelief_version() { return osgReliefGetVersion(); }
