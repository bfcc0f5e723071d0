// The metric catalog (metrics/metric_catalog.h): names unique, every list
// drawn from the catalog, every key a result writes declared.
#include "metrics/metric_catalog.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "metrics/aggregate.h"
#include "metrics/closed_loop.h"

namespace occloop {
namespace {

std::set<std::string> CatalogNames() {
  std::set<std::string> names;
  for (const MetricDecl* d : metric::kCatalog) names.insert(d->name);
  return names;
}

bool InCatalog(const MetricDecl* d) {
  for (const MetricDecl* c : metric::kCatalog) {
    if (c == d) return true;
  }
  return false;
}

TEST(MetricCatalogTest, NamesAreUnique) {
  EXPECT_EQ(CatalogNames().size(), std::size(metric::kCatalog));
  for (const MetricDecl* d : metric::kCatalog) {
    EXPECT_EQ(FindMetric(d->name), d) << d->name;
    EXPECT_NE(std::string(d->unit), "") << d->name;
    EXPECT_NE(std::string(d->description), "") << d->name;
  }
  EXPECT_EQ(FindMetric("no_such_metric"), nullptr);
}

TEST(MetricCatalogTest, SuiteMetricsReadDeclaredPerRunFields) {
  for (const MetricDecl* d : metric::kCatalog) {
    SCOPED_TRACE(d->name);
    if (d->aggregation == Aggregation::kNone) {
      EXPECT_TRUE(d->per_run) << "a metric that is neither per run nor aggregated";
      continue;
    }
    EXPECT_TRUE(SourceOf(*d).per_run);
    EXPECT_TRUE(InCatalog(&SourceOf(*d)));
    if (d->aggregation == Aggregation::kPooled) {
      ASSERT_NE(d->source, nullptr);
      ASSERT_NE(d->denominator, nullptr);
      EXPECT_TRUE(d->denominator->per_run);
      EXPECT_TRUE(InCatalog(d->denominator));
    } else {
      EXPECT_EQ(d->denominator, nullptr);
    }
  }
}

TEST(MetricCatalogTest, EveryOutputListIsDrawnFromTheCatalog) {
  for (const MetricDecl* d : metric::kCsvColumns) EXPECT_TRUE(InCatalog(d) && d->per_run) << d->name;
  for (const MetricDecl* d : metric::kReportRunColumns) EXPECT_TRUE(InCatalog(d) && d->per_run) << d->name;
  for (const MetricDecl* d : metric::kScenarioKeyMetrics) EXPECT_TRUE(InCatalog(d) && d->per_run) << d->name;
  for (const MetricDecl* d : metric::kTerminalByTypeColumns) {
    EXPECT_TRUE(InCatalog(d) && d->aggregation != Aggregation::kNone) << d->name;
  }
  for (const metric::TerminalColumn& c : metric::kTerminalRunColumns) {
    EXPECT_TRUE(InCatalog(c.metric) && c.metric->aggregation != Aggregation::kNone) << c.metric->name;
  }
  EXPECT_NE(metric::kDefaultCheckMetric->aggregation, Aggregation::kNone);
}

// Every key of ClosedLoopMetrics::ToJson is a declared per-run field (the
// online occupancy scores are checked in tests/runner).
TEST(MetricCatalogTest, EveryKeyAResultWritesIsDeclared) {
  ClosedLoopMetrics m;
  m.ade_m = 1.0;
  m.fde_m = 2.0;
  m.decisions = 4;
  m.gate_rejections = 1;
  m.gate_rejection_reasons["collision"] = 1;
  const nlohmann::json j = m.ToJson();
  for (const auto& [key, value] : j.items()) {
    const MetricDecl* d = FindMetric(key.c_str());
    ASSERT_NE(d, nullptr) << key << " is written by ClosedLoopMetrics::ToJson but not declared";
    EXPECT_TRUE(d->per_run) << key;
  }
}

// summary.json's metrics are exactly the catalog's suite metrics, and each
// run's values are keyed by them.
TEST(MetricCatalogTest, SummaryHoldsTheSuiteMetrics) {
  RunRecord r;
  r.run_id = "a-s1";
  r.scenario = "a";
  r.scenario_type = "t";
  r.ok = true;
  r.metrics = ClosedLoopMetrics().ToJson();
  const nlohmann::json summary = BuildSuiteSummary({r});
  std::set<std::string> suite;
  for (const MetricDecl* d : SuiteMetrics()) suite.insert(d->name);
  std::set<std::string> written, values;
  const nlohmann::json& suite_json = summary["metrics"];
  for (const auto& [key, v] : suite_json.items()) {
    written.insert(key);
    EXPECT_EQ(v["higher_is_better"].get<bool>(), FindMetric(key.c_str())->higher_is_better) << key;
  }
  const nlohmann::json& run_values = summary["runs"][0]["values"];
  for (const auto& [key, v] : run_values.items()) values.insert(key);
  EXPECT_EQ(written, suite);
  EXPECT_EQ(values, suite);
}

}  // namespace
}  // namespace occloop
