// .osgt / .osgb serialization of ReliefLOD, registered with libosgRelief. Its children (the mesh,
// possibly an osg::PagedLOD naming its file, and the ReliefImposter) are written by osg::Group's
// wrapper; this one adds the switching settings.
#include <osgRelief/ReliefLOD>

#include <osg/Notify>
#include <osgDB/InputStream>
#include <osgDB/ObjectWrapper>
#include <osgDB/OutputStream>
#include <osgDB/Registry>

namespace {

bool checkThresholdMode(const osgRelief::ReliefLOD&) { return true; }

bool writeThresholdMode(osgDB::OutputStream& os, const osgRelief::ReliefLOD& node)
{
    os << std::string(node.getThresholdMode() == osgRelief::ReliefLOD::ThresholdMode::Pixels ? "pixels" : "geometric-error")
       << std::endl;
    return true;
}

bool readThresholdMode(osgDB::InputStream& is, osgRelief::ReliefLOD& node)
{
    std::string name;
    is >> name;
    if (name == "pixels") node.setThresholdMode(osgRelief::ReliefLOD::ThresholdMode::Pixels);
    else if (name == "geometric-error") node.setThresholdMode(osgRelief::ReliefLOD::ThresholdMode::GeometricError);
    else
    {
        OSG_WARN << "osgRelief::ReliefLOD serializer: ThresholdMode: '" << name
                 << "' is neither pixels nor geometric-error; keeping pixels" << std::endl;
        return false;
    }
    return true;
}

}

REGISTER_OBJECT_WRAPPER(osgRelief_ReliefLOD, new osgRelief::ReliefLOD, osgRelief::ReliefLOD,
                        "osg::Object osg::Node osg::Group osgRelief::ReliefLOD")
{
    ADD_USER_SERIALIZER(ThresholdMode);
    ADD_DOUBLE_SERIALIZER(Threshold, 200.0);
    ADD_DOUBLE_SERIALIZER(Hysteresis, 0.1);
    ADD_DOUBLE_SERIALIZER(CrossFadeBand, 0.0);
    ADD_DOUBLE_SERIALIZER(MaxScreenSpaceError, 1.0);
    ADD_DOUBLE_SERIALIZER(GeometricError, -1.0);
}
