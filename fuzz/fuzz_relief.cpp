// libFuzzer target: the .relief parser, whole and header only. Any input must give an asset or an error naming the
// field, never a crash; an accepted asset must encode and parse back to the same bytes.
#include <osgRelief/ReliefAsset>

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    osgRelief::ReliefAsset asset;
    std::string error;
    // The header alone (what a damaged file still says about its mesh) must never crash either.
    if (!osgRelief::parseReliefAssetHeader(data, size, "fuzz.relief", asset, error) && error.empty()) std::abort();
    asset = osgRelief::ReliefAsset();
    error.clear();
    if (!osgRelief::parseReliefAsset(data, size, "fuzz.relief", asset, error))
    {
        if (error.empty()) std::abort(); // a refusal must say why
        return 0;
    }
    const std::vector<std::uint8_t> bytes = osgRelief::encodeReliefAsset(asset);
    osgRelief::ReliefAsset again;
    if (!osgRelief::parseReliefAsset(bytes.data(), bytes.size(), "re-encoded", again, error)) std::abort();
    if (osgRelief::encodeReliefAsset(again) != bytes) std::abort();
    return 0;
}
