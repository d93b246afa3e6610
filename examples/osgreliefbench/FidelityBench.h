// osgreliefbench --fidelity: the default bake of real models against their meshes, from every side
// (doc/design.md, "Fidelity").
#pragma once

#include <osgRelief/FidelityMeter>
#include <osgRelief/ReliefBaker>

#include <string>
#include <vector>

struct FidelityBenchOptions
{
    std::vector<std::string> models; ///< model files
    std::string corpus;              ///< a folder: its manifest.tsv (scenes/corpus.sh), else every model file under it
    bool corpusIfPresent = false;    ///< a missing corpus is said and skipped, not an error (--quick)
    int archetypes = 0;              ///< also the first N of the city's archetypes
    bool objects = false;            ///< also the report's own objects (car, statue)
    int limit = 0;                   ///< this many models, spread evenly over the list (0: all)
    std::vector<int> sizes{200};     ///< bounding-sphere diameters in pixels
    int supersample = 4;
    osgRelief::FidelityLights lights = osgRelief::FidelityLights::Headlight;
    osgRelief::BakeOptions bake;     ///< what the user gets by default, unless set
    std::string method = "maxmip";
    std::string markdown, csv, pictures;
    /** A folder of bakes to reuse: each model's asset is read from `<assets>/<key>.relief` (the key
      * ReliefLODBuilder's cache uses: the mesh, every bake option, the library and bake revision)
      * when it is there, else baked and written there. For measuring imposter-only changes without
      * baking again (and without the bake's run-to-run noise). Empty: bake every model. */
    std::string assets;
    bool allPictures = false;        ///< a picture of every direction, not only the worst
    bool debugViews = false;         ///< the imposter shows which view colours each pixel (ReliefImposter::setOutputView)
    bool offGrid = false;            ///< the 14 directions turned off the axes (fidelityDirectionsOffGrid)
    bool check = false;              ///< exit 1 unless every figure is finite and the self-check holds
    /** Also the measure's own floor per model: the mesh at supersample x supersample against the
      * mesh at twice that, from the same directions: how far the reference itself is from a finer
      * one (an imposter drawn at the reference's samples can still come closer to it). */
    bool floor = false;
};

int runFidelity(const FidelityBenchOptions& options);

/** A scene for the scene benchmark (osgreliefcity SCENE --bench): rooms on a grid, each its own
  * transform holding furniture of the corpus on a 3 x 3 grid of spots; most models shared by many
  * placements, one of them also as an equal deep copy, the last two models placed once. */
struct TownSceneOptions
{
    std::string corpus;   ///< as FidelityBenchOptions::corpus
    std::string out;      ///< the scene file to write (.osgb, .osgt)
    int models = 12;      ///< models spread evenly over the corpus
    int placements = 240; ///< placed objects in all
    unsigned seed = 7;
};

int writeTownScene(const TownSceneOptions& options);
