// libFuzzer target: osgdb_gltf's conversion of a glTF (JSON or glb) into an OSG graph. Any input
// must give a graph or an error, never a crash.
#define OSGRELIEF_GLTF_FUZZ 1
#include "../osgplugin/gltf/ReaderWriterGLTF.cpp"

// The reader's warnings (an image it leaves out, say) are part of what it does; printed for
// every input they would only slow the search.
extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    osg::setNotifyLevel(osg::FATAL);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    std::string error;
    osg::ref_ptr<osg::Node> node = osgReliefGltfFromMemory(data, size, error);
    if (node) node->getBound(); // walk what was built
    return 0;
}
