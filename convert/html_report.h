// The HTML report (--html): one self-contained page that opens offline, with a plot per channel
// (samples, the fitted curve, keys with their tangent handles, the tolerance band) and its error
// over time, worst first and grouped by joint, with zoom and pan in time, a search box and sorting.
#pragma once

#include <string>

#include "convert/report.h"
#include "fit/samples.h"
#include "runtime/clip.h"

namespace keyfit {

// The page for one fit or verification: `report` measured of `clip` (the keys as written) against
// `samples` (the source as fitted), their channels in the same order as the report's.
// Text made safe inside HTML elements and quoted attributes (< > & ").
std::string HtmlEscape(const std::string& s);

std::string FormatHtmlReport(const FileReport& report, const Samples& samples, const Clip& clip,
                             const std::string& command);

}  // namespace keyfit
