// A minimal SVG writer for the peer comparison's figures: grouped bar charts, one
// panel per metric, so a reader sees the methods side by side without extra tools.
#pragma once

#include <string>
#include <vector>

namespace keystone::peers {

struct BarSeries {
  std::string name;            // the method, shown in the legend
  std::vector<double> values;  // one per group
};

struct BarPanel {
  std::string title;  // e.g. "bad-2 (% of estimated pixels)"
  std::vector<std::string> groups;
  std::vector<BarSeries> series;
};

// Panels stacked vertically, each with its axis scaled to its largest value.
std::string bar_chart_svg(const std::vector<BarPanel>& panels);

}  // namespace keystone::peers
