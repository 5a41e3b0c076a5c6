#include "svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace keystone::peers {

namespace {

constexpr const char* kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"};
constexpr int kPanelHeight = 220, kTop = 30, kLeft = 60, kGroupWidth = 90, kBarGap = 4;

std::string format(const char* pattern, double a, double b = 0, double c = 0, double d = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, pattern, a, b, c, d);
  return buffer;
}

std::string escaped(const std::string& text) {
  std::string out;
  for (const char ch : text) {
    if (ch == '<') out += "&lt;";
    else if (ch == '>') out += "&gt;";
    else if (ch == '&') out += "&amp;";
    else out += ch;
  }
  return out;
}

// A round axis maximum: 1, 2 or 5 times a power of ten, at least the largest value.
double axis_top(double largest) {
  if (!(largest > 0)) return 1;
  const double power = std::pow(10.0, std::floor(std::log10(largest)));
  for (const double step : {1.0, 2.0, 5.0, 10.0}) {
    if (step * power >= largest) return step * power;
  }
  return 10 * power;
}

}  // namespace

std::string bar_chart_svg(const std::vector<BarPanel>& panels) {
  std::size_t groups = 1;
  for (const BarPanel& p : panels) groups = std::max(groups, p.groups.size());
  const int width = kLeft + static_cast<int>(groups) * kGroupWidth + 160;
  const int height = static_cast<int>(panels.size()) * (kPanelHeight + 70) + kTop;
  std::string svg = format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                           "font-family=\"sans-serif\" font-size=\"11\">\n",
                           width, height);
  svg += format("<rect width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n", width, height);
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const BarPanel& p = panels[k];
    const double y0 = kTop + static_cast<double>(k) * (kPanelHeight + 70);
    const double base = y0 + kPanelHeight;
    double largest = 0;
    for (const BarSeries& s : p.series) {
      for (const double v : s.values) {
        if (std::isfinite(v)) largest = std::max(largest, v);
      }
    }
    const double top = axis_top(largest);
    svg += "<text x=\"" + std::to_string(kLeft) + "\" y=\"" + format("%.0f", y0 - 10) +
           "\" font-size=\"13\" font-weight=\"bold\">" + escaped(p.title) + "</text>\n";
    for (int tick = 0; tick <= 4; ++tick) {
      const double y = base - kPanelHeight * tick / 4.0;
      svg += format("<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", kLeft, y,
                    kLeft + static_cast<double>(groups) * kGroupWidth, y);
      svg += format("<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n", kLeft - 4, y + 4, top * tick / 4);
    }
    const double bar = (kGroupWidth - 2.0 * kBarGap) / std::max<std::size_t>(p.series.size(), 1);
    for (std::size_t g = 0; g < p.groups.size(); ++g) {
      const double gx = kLeft + static_cast<double>(g) * kGroupWidth;
      for (std::size_t s = 0; s < p.series.size(); ++s) {
        const double v = g < p.series[s].values.size() ? p.series[s].values[g] : NAN;
        if (!std::isfinite(v)) continue;
        const double h = kPanelHeight * std::min(v, top) / top;
        svg += format("<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" ", gx + kBarGap + bar * s, base - h,
                      bar - 1, h);
        svg += std::string("fill=\"") + kColors[s % std::size(kColors)] + "\"><title>" + escaped(p.series[s].name) +
               ": " + format("%.3g", v) + "</title></rect>\n";
      }
      svg += format("<text transform=\"translate(%.1f,%.1f) rotate(35)\">", gx + kGroupWidth / 2.0, base + 12) +
             escaped(p.groups[g]) + "</text>\n";
    }
    for (std::size_t s = 0; s < p.series.size(); ++s) {
      const double lx = kLeft + static_cast<double>(groups) * kGroupWidth + 16, ly = y0 + 16.0 * s;
      svg += format("<rect x=\"%.0f\" y=\"%.0f\" width=\"10\" height=\"10\" ", lx, ly) + "fill=\"" +
             kColors[s % std::size(kColors)] + "\"/>\n";
      svg += format("<text x=\"%.0f\" y=\"%.0f\">", lx + 14, ly + 9) + escaped(p.series[s].name) + "</text>\n";
    }
  }
  return svg + "</svg>\n";
}

}  // namespace keystone::peers
