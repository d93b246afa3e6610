#include <osgRelief/Version>

#ifndef OSGRELIEF_VERSION_STRING
#error "OSGRELIEF_VERSION_STRING must be defined by the build"
#endif

extern "C" const char* osgReliefGetVersion() { return OSGRELIEF_VERSION_STRING; }
