#include "metrics/metric_catalog.h"

#include <cstring>

namespace occloop {

const std::vector<const MetricDecl*>& SuiteMetrics() {
  static const std::vector<const MetricDecl*> suite = [] {
    std::vector<const MetricDecl*> out;
    for (const MetricDecl* d : metric::kCatalog) {
      if (d->aggregation != Aggregation::kNone) out.push_back(d);
    }
    return out;
  }();
  return suite;
}

const MetricDecl* FindMetric(const char* name) {
  for (const MetricDecl* d : metric::kCatalog) {
    if (std::strcmp(d->name, name) == 0) return d;
  }
  return nullptr;
}

}  // namespace occloop
