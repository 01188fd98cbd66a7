// The allow-list of Ipopt options a problem may set (solver/ipopt_options.h): every rule agrees
// with Ipopt's own registry, and every other name, type and value is refused naming the option.

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpRegOptions.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/ipopt_options.h"
#include "solver/problem.h"
#include "test_support.h"

namespace rlc {
namespace {

using nlohmann::json;
using Type = IpoptOptionRule::Type;

// Each rule names an option Ipopt 3.11 registers, with the same type, a range inside Ipopt's and
// values Ipopt accepts; and Ipopt takes the allowed extremes when they are set.
TEST(IpoptOptionsTest, EveryRuleAgreesWithIpoptsRegistry) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  const Ipopt::SmartPtr<Ipopt::RegisteredOptions> registry = app->RegOptions();
  ASSERT_GT(IpoptOptionRules().size(), 30u);
  for (const IpoptOptionRule& rule : IpoptOptionRules()) {
    SCOPED_TRACE(rule.name);
    const Ipopt::SmartPtr<const Ipopt::RegisteredOption> option = registry->GetOption(rule.name);
    ASSERT_TRUE(Ipopt::IsValid(option)) << "Ipopt has no option " << rule.name;
    switch (rule.type) {
      case Type::kString:
        ASSERT_EQ(option->Type(), Ipopt::OT_String);
        ASSERT_FALSE(rule.values.empty());
        for (const std::string& value : rule.values) {
          EXPECT_TRUE(option->IsValidStringSetting(value)) << value;
          EXPECT_TRUE(app->Options()->SetStringValue(rule.name, value)) << value;
        }
        break;
      case Type::kInteger:
        ASSERT_EQ(option->Type(), Ipopt::OT_Integer);
        EXPECT_LE(rule.lower, rule.upper);
        for (const double v : {rule.lower, rule.upper}) {
          EXPECT_TRUE(option->IsValidIntegerSetting(static_cast<Ipopt::Index>(v))) << v;
          EXPECT_TRUE(app->Options()->SetIntegerValue(rule.name, static_cast<Ipopt::Index>(v))) << v;
        }
        for (const int v : rule.integers) EXPECT_TRUE(option->IsValidIntegerSetting(v)) << v;
        break;
      case Type::kNumber: {
        ASSERT_EQ(option->Type(), Ipopt::OT_Number);
        EXPECT_TRUE(std::isfinite(rule.lower) && std::isfinite(rule.upper));
        EXPECT_LT(rule.lower, rule.upper);
        // The nearest values the rule accepts at each end.
        const double low = rule.lower_open ? std::nextafter(rule.lower, rule.upper) : rule.lower;
        const double high = rule.upper_open ? std::nextafter(rule.upper, rule.lower) : rule.upper;
        for (const double v : {low, high}) {
          EXPECT_TRUE(option->IsValidNumberSetting(v)) << v;
          EXPECT_TRUE(app->Options()->SetNumericValue(rule.name, v)) << v;
        }
        break;
      }
    }
  }
}

TEST(IpoptOptionsTest, NoRuleNamesAFileOutputOrARlcSetting) {
  for (const IpoptOptionRule& rule : IpoptOptionRules()) {
    SCOPED_TRACE(rule.name);
    for (const char* part : {"file", "print", "output", "derivative_test", "timing"}) {
      EXPECT_EQ(rule.name.find(part), std::string::npos) << part;
    }
    for (const char* set : {"max_iter", "tol", "constr_viol_tol", "max_cpu_time", "hessian_approximation",
                            "linear_solver", "sb"}) {
      EXPECT_NE(rule.name, set);
    }
  }
}

// What ValidateIpoptOptions does with one option: "" when accepted, else the error's pointer and
// detail.
struct Case {
  std::string name;
  json options;
  std::string pointer;  // "" when accepted
  std::string detail;   // a part of the message
};

TEST(IpoptOptionsTest, AcceptsAllowedValuesAndRefusesEverythingElseNamingTheOption) {
  const std::string big(4 << 20, 'a');
  const std::vector<Case> cases = {
      {"adaptive barrier", {{"mu_strategy", "adaptive"}}, "", ""},
      {"several", {{"mu_strategy", "monotone"}, {"mu_init", 1e-3}, {"max_soc", 0}, {"bound_frac", 0.5}}, "", ""},
      {"integer for a number", {{"obj_scaling_factor", 100}}, "", ""},
      {"empty object", json::object(), "", ""},
      // Names that are not on the list, however written.
      {"output file", {{"output_file", "/tmp/x.log"}}, "/solver/ipopt/output_file", "file"},
      {"options file", {{"option_file_name", "/etc/passwd"}}, "/solver/ipopt/option_file_name", "file"},
      {"upper case", {{"OUTPUT_FILE", "x"}}, "/solver/ipopt/OUTPUT_FILE", "not an Ipopt option"},
      {"trailing space", {{"output_file ", "x"}}, "/solver/ipopt/output_file ", "not an Ipopt option"},
      {"prefixed", {{"ipopt.output_file", "x"}}, "/solver/ipopt/ipopt.output_file", "not an Ipopt option"},
      {"restoration prefix", {{"resto.output_file", "x"}}, "/solver/ipopt/resto.output_file", "not an Ipopt option"},
      {"file print level", {{"file_print_level", 5}}, "/solver/ipopt/file_print_level", "not an Ipopt option"},
      {"derivative test", {{"derivative_test", "first-order"}}, "/solver/ipopt/derivative_test", "not an Ipopt option"},
      {"unknown", {{"no_such_option", 1}}, "/solver/ipopt/no_such_option", "not an Ipopt option"},
      {"slash in the name", {{"a/b", 1}}, "/solver/ipopt/a~1b", "not an Ipopt option"},
      {"set by rlc", {{"tol", 1e-3}}, "/solver/ipopt/tol", "set by rlc"},
      {"print level", {{"print_level", 12}}, "/solver/ipopt/print_level", "set by rlc"},
      {"hessian", {{"hessian_approximation", "exact"}}, "/solver/ipopt/hessian_approximation", "set by rlc"},
      // Strings: only the named values.
      {"unknown value", {{"mu_strategy", "fast"}}, "/solver/ipopt/mu_strategy", "one of \"monotone\", \"adaptive\""},
      {"case of a value", {{"mu_strategy", "Adaptive"}}, "/solver/ipopt/mu_strategy", "one of"},
      {"huge string", {{"mu_strategy", big}}, "/solver/ipopt/mu_strategy", "one of"},
      {"newlines", {{"mu_strategy", "adaptive\nrlc serve: FORGED shutting down"}}, "/solver/ipopt/mu_strategy", "one of"},
      {"number for a string", {{"mu_strategy", 1}}, "/solver/ipopt/mu_strategy", "(got number)"},
      {"scaling that needs HSL", {{"nlp_scaling_method", "equilibration-based"}}, "/solver/ipopt/nlp_scaling_method", "one of"},
      // Numbers: type and range.
      {"string for a number", {{"mu_init", "0.1"}}, "/solver/ipopt/mu_init", "a number in (0, 1000] (got string)"},
      {"bool", {{"mu_init", true}}, "/solver/ipopt/mu_init", "(got boolean)"},
      {"null", {{"mu_init", nullptr}}, "/solver/ipopt/mu_init", "(got null)"},
      {"array", {{"mu_init", json::array({1})}}, "/solver/ipopt/mu_init", "(got array)"},
      {"object", {{"mu_init", json::object()}}, "/solver/ipopt/mu_init", "(got object)"},
      {"open lower end", {{"mu_init", 0.0}}, "/solver/ipopt/mu_init", "(got 0)"},
      {"above", {{"mu_init", 1e4}}, "/solver/ipopt/mu_init", "(got 10000)"},
      {"closed upper end", {{"bound_frac", 0.5}}, "", ""},
      {"above a closed end", {{"bound_frac", 0.51}}, "/solver/ipopt/bound_frac", "(0, 0.5]"},
      {"open upper end", {{"mu_linear_decrease_factor", 1.0}}, "/solver/ipopt/mu_linear_decrease_factor", "(0, 1)"},
      {"negative scaling (a maximisation)", {{"obj_scaling_factor", -1}}, "/solver/ipopt/obj_scaling_factor", "(got -1)"},
      {"huge", {{"diverging_iterates_tol", 1e300}}, "/solver/ipopt/diverging_iterates_tol", "(got 1e+300)"},
      // Integers: whole numbers only.
      {"fraction for an integer", {{"max_soc", 1.5}}, "/solver/ipopt/max_soc", "an integer in [0, 100] (got number)"},
      {"integer below", {{"watchdog_trial_iter_max", 0}}, "/solver/ipopt/watchdog_trial_iter_max", "[1, 100]"},
      {"integer above", {{"limited_memory_max_history", 501}}, "/solver/ipopt/limited_memory_max_history", "(got 501)"},
      {"negative integer allowed", {{"mumps_scaling", -2}}, "", ""},
      // Integers from a list: MUMPS's orderings that give the same iterates every run.
      {"PORD", {{"mumps_pivot_order", 4}}, "", ""},
      {"SCOTCH", {{"mumps_pivot_order", 3}}, "/solver/ipopt/mumps_pivot_order",
       "one of 0, 2, 4, 6 (got 3): SCOTCH (3) orders differently from run to run"},
      {"automatic", {{"mumps_pivot_order", 7}}, "/solver/ipopt/mumps_pivot_order", "(got 7)"},
      {"METIS", {{"mumps_pivot_order", 5}}, "/solver/ipopt/mumps_pivot_order", "(got 5)"},
      {"a given ordering", {{"mumps_pivot_order", 1}}, "/solver/ipopt/mumps_pivot_order", "(got 1)"},
      // Not an object.
      {"array of options", json::array({"mu_strategy"}), "/solver/ipopt", "must be an object"},
      {"string", "mu_strategy adaptive", "/solver/ipopt", "must be an object"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    try {
      ValidateIpoptOptions(c.options, "/solver/ipopt");
      EXPECT_EQ(c.pointer, "") << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), c.pointer) << e.what();
      EXPECT_NE(e.detail().find(c.detail), std::string::npos) << e.detail();
      // The message is one line and does not echo the client's value.
      EXPECT_EQ(e.detail().find('\n'), std::string::npos);
      EXPECT_LT(e.detail().size(), 400u);
    }
  }
}

// The problem parser applies the list, and keeps what it accepted for the solver.
TEST(IpoptOptionsTest, TheProblemParserAppliesTheList) {
  json problem = ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_robust.json"));
  problem["solver"]["ipopt"] = {{"mu_strategy", "adaptive"}, {"max_soc", 2}};
  EXPECT_EQ(ParseProblem(problem).solver.ipopt, problem["solver"]["ipopt"]);
  problem["solver"]["ipopt"] = {{"mu_strategy", "adaptive"}, {"output_file", "x"}};
  try {
    ParseProblem(problem);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/solver/ipopt/output_file");
  }
}

TEST(IpoptOptionsTest, TheSchemaListsEveryRuleAndNothingElse) {
  const json schema = IpoptOptionsSchema();
  EXPECT_EQ(schema.at("additionalProperties"), false);
  EXPECT_EQ(schema.at("properties").size(), IpoptOptionRules().size());
  EXPECT_EQ(schema.at("properties").at("mu_strategy").at("enum"), json::array({"monotone", "adaptive"}));
  EXPECT_EQ(schema.at("properties").at("mu_init").at("minimum"), 0.0);
  EXPECT_EQ(schema.at("properties").at("mu_init").at("exclusiveMinimum"), true);
  EXPECT_EQ(schema.at("properties").at("mu_init").at("maximum"), 1000.0);
  EXPECT_FALSE(schema.at("properties").at("mu_init").contains("exclusiveMaximum"));
  EXPECT_EQ(schema.at("properties").at("max_soc").at("type"), "integer");
  EXPECT_FALSE(schema.at("properties").at("max_soc").contains("enum"));
  EXPECT_EQ(schema.at("properties").at("mumps_pivot_order").at("enum"), json::array({0, 2, 4, 6}));
}

}  // namespace
}  // namespace rlc
