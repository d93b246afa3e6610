// osgreliefbench --report: every method rendered against the mesh (the paper's Table 1 and Fig. 12).
#pragma once

#include <string>
#include <vector>

struct ReportOptions
{
    bool quick = false;           ///< terrain and car, 32^2 and 64^2, 45 degrees (well under 2 minutes)
    std::vector<int> resolutions; ///< instead of 32..1024 (or the quick set)
    std::string markdown, csv, plot;
};

int runReport(const ReportOptions& options);

/** osgreliefbench --layouts: the city's archetypes baked with cube6, box6 and auto, each imposter
  * rendered against its mesh (PSNR, coverage mismatch) with its bake time. `quick`: 3 archetypes. */
int runLayouts(const ReportOptions& options);
