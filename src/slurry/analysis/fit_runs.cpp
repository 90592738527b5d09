#include "slurry/analysis/fit_runs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "slurry/analysis/fits.hpp"
#include "slurry/core/error.hpp"
#include "slurry/core/units.hpp"
#include "slurry/interactions/repulsion.hpp"

namespace slurry {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json num_or_null(std::optional<double> v) {
  return v && std::isfinite(*v) ? json(*v) : json(nullptr);
}
json num_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// --- summary.json -------------------------------------------------------------------------

std::optional<double> opt_number(const json& j, const char* field, const fs::path& file) {
  if (!j.contains(field) || j[field].is_null()) return std::nullopt;
  if (!j[field].is_number())
    throw InputError(file.string(), fmt::format("{} = {}", field, j[field].dump()), "a number or null");
  return j[field].get<double>();
}

double req_number(const json& j, const char* field, const fs::path& file) {
  const auto v = opt_number(j, field, file);
  if (!v)
    throw InputError(file.string(), fmt::format("{} missing or null", field),
                     "a summary.json written by `slurry run` (needs eta_r, phi, shear_rate)");
  return *v;
}

void read_summary(RunRecord& r, const fs::path& file) {
  std::ifstream in(file);
  if (!in)
    throw InputError(file.string(), "not found",
                     "a finished run folder (DIR/summary.json is written by `slurry run` at its end)");
  json j;
  try {
    in >> j;
  } catch (const json::parse_error& e) {
    throw InputError(file.string(), "corrupt", std::string("valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(file.string(), "not an object", "a JSON object with eta_r, phi, ...");
  r.eta_r = req_number(j, "eta_r", file);
  r.phi = req_number(j, "phi", file);
  r.shear_rate = req_number(j, "shear_rate", file);
  r.eta_r_err = opt_number(j, "eta_r_err", file).value_or(0.0);
  r.eta_r_wall = opt_number(j, "eta_r_wall", file);
  r.rate_ratio = opt_number(j, "rate_ratio", file);
  r.h_bar = opt_number(j, "h_bar", file);
  if (j.contains("name") && j["name"].is_string()) r.name = j["name"].get<std::string>();
  for (const char* obj : {"contributions", "contributions_err"}) {
    if (!j.contains(obj) || !j[obj].is_object()) continue;
    auto& dst = std::string(obj) == "contributions" ? r.contributions : r.contributions_err;
    for (const auto& [k, v] : j[obj].items())
      if (v.is_number()) dst[k] = v.get<double>();
  }
}

// --- case.toml ------------------------------------------------------------------------------

struct TomlReader {
  const toml::table& root;
  fs::path file;

  toml::node_view<const toml::node> node(const std::string& key) const { return root.at_path(key); }
  double to_si(const toml::node& n, Dimension d, const std::string& key) const {
    if (auto v = n.value<double>()) return *v;
    if (auto s = n.value<std::string>()) return parse_quantity(*s, d, file.string() + ": " + key);
    throw InputError(file.string() + ": " + key, "not a number", "a number (SI) or a quantity string");
  }
  std::optional<double> quantity(const std::string& key, Dimension d) const {
    auto n = node(key);
    if (!n) return std::nullopt;
    if (auto s = n.value<std::string>(); s && (*s == "auto" || s->empty())) return std::nullopt;
    return to_si(*n.node(), d, key);
  }
  double quantity_or(const std::string& key, Dimension d, double fallback) const {
    return quantity(key, d).value_or(fallback);
  }
  std::vector<double> list(const std::string& key, Dimension d) const {
    std::vector<double> out;
    auto n = node(key);
    if (!n) return out;
    if (const auto* arr = n.as_array()) {
      for (const auto& e : *arr) out.push_back(to_si(e, d, key));
    } else {
      out.push_back(to_si(*n.node(), d, key));
    }
    return out;
  }
  bool flag(const std::string& key, bool fallback) const { return node(key).value_or(fallback); }
  std::string text(const std::string& key, const std::string& fallback) const {
    return node(key).value_or(fallback);
  }
};

void read_case(RunRecord& r, const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError(file.string(), "not found",
                     "the resolved case.toml that `slurry run` writes beside summary.json");
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string(), fmt::format("line {}", e.source().begin.line),
                     std::string("valid TOML: ") + std::string(e.description()));
  }
  const TomlReader t{root, file};
  r.friction = t.quantity_or("particles.friction", Dimension::Dimensionless, 1.0);
  r.viscosity = t.quantity_or("fluid.viscosity", Dimension::Viscosity, 1e-3);
  r.phi_case = t.quantity_or("particles.volume_fraction", Dimension::Dimensionless, r.phi);
  r.radii = t.list("particles.radii", Dimension::Length);
  r.asperities = t.list("particles.asperities", Dimension::Length);
  r.repulsion = t.flag("repulsion.enabled", false);
  r.lubrication = t.flag("lubrication.enabled", false);
  r.debye_length = t.quantity_or("repulsion.debye_length", Dimension::Length, 0.0);
  r.F0 = t.quantity("repulsion.force", Dimension::Force);
  r.case_rate_ratio = t.quantity("repulsion.rate_ratio", Dimension::Dimensionless);
  r.fluid_model = t.text("fluid.model", "prescribed");
  // Another drag law (fluid.drag = "stokes") is another material: never fitted with Di Felice's runs.
  const std::string drag = t.text("fluid.drag", "di-felice");
  if (drag != "di-felice") r.fluid_model += " (" + drag + " drag)";
  r.boundary = t.text("domain.boundary", "walls");
  if (r.radii.empty() || std::any_of(r.radii.begin(), r.radii.end(), [](double v) { return !(v > 0); }))
    throw InputError(file.string() + ": particles.radii", "missing or not positive", "1 or 2 lengths > 0");
  if (r.repulsion && !(r.debye_length > 0))
    throw InputError(file.string() + ": repulsion.debye_length", fmt::format("{}", r.debye_length), "> 0");
}

std::string join_g(const std::vector<double>& v, double scale) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:g}", i ? "/" : "", v[i] * scale);
  return s;
}

// --- grouping ---------------------------------------------------------------------------------

// Runs that differ only in phi and/or the rate ratio belong to one material group.
std::string material_label(const RunRecord& r) {
  return fmt::format("mu={:g}, {}, a={}um, {}, {}, lubrication {}", r.friction,
                     r.repulsion ? fmt::format("repulsion lambda_D={:.4g}nm", r.debye_length * 1e9)
                                 : std::string("no repulsion"),
                     join_g(r.radii, 1e6), r.fluid_model, r.boundary, r.lubrication ? "on" : "off");
}
// The same but without friction and repulsion: which non-repulsive groups can lend a phi_j.
std::string base_label(const RunRecord& r) {
  return fmt::format("a={}um, {}, {}, lubrication {}", join_g(r.radii, 1e6), r.fluid_model, r.boundary,
                     r.lubrication ? "on" : "off");
}

bool close(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

json parameter_json(const FitParameter& p) {
  return {{"value", p.value},
          {"fixed", p.fixed},
          {"std_error", p.fixed ? json(0.0) : num_or_null(p.std_error)},
          {"ci95", p.fixed ? json::array({p.value, p.value})
                           : json::array({num_or_null(p.ci_low), num_or_null(p.ci_high)})}};
}

}  // namespace

double RunRecord::a() const { return radii.size() >= 2 ? std::sqrt(radii[0] * radii[1]) : radii.at(0); }
double RunRecord::delta() const {
  if (asperities.empty()) return 0.0;
  return asperities.size() >= 2 ? std::sqrt((2 * asperities[0]) * (2 * asperities[1])) : 2 * asperities[0];
}

RunRecord read_run(const fs::path& dir) {
  RunRecord r;
  r.dir = dir;
  read_summary(r, dir / "summary.json");
  read_case(r, dir / "case.toml");
  if (r.name.empty()) r.name = dir.filename().string();
  return r;
}

std::vector<fs::path> expand_run_dirs(const std::vector<std::string>& args) {
  std::vector<fs::path> out;
  for (const auto& a : args) {
    const fs::path p(a);
    std::error_code ec;
    if (fs::is_regular_file(p / "summary.json", ec) || !fs::is_directory(p, ec)) {
      out.push_back(p);  // a run, or something read_run will name in its error
      continue;
    }
    std::vector<fs::path> subs;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_directory() && fs::is_regular_file(e.path() / "summary.json", ec)) subs.push_back(e.path());
    std::sort(subs.begin(), subs.end());
    if (subs.empty()) out.push_back(p);
    out.insert(out.end(), subs.begin(), subs.end());
  }
  return out;
}

json analyze_runs(const std::vector<RunRecord>& runs, const AnalyzeOptions& o) {
  json report;
  report["schema"] = "slurry-analyze/1";

  // Material groups, in order of first appearance.
  std::vector<std::string> labels;
  std::vector<int> group_of(runs.size());
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string l = material_label(runs[i]);
    auto it = std::find(labels.begin(), labels.end(), l);
    if (it == labels.end()) { labels.push_back(l); it = labels.end() - 1; }
    group_of[i] = static_cast<int>(it - labels.begin());
  }
  auto gid = [](int g) { return fmt::format("G{}", g + 1); };

  json groups = json::array();
  for (size_t g = 0; g < labels.size(); ++g) {
    json members = json::array();
    const RunRecord* first = nullptr;
    for (size_t i = 0; i < runs.size(); ++i)
      if (group_of[i] == static_cast<int>(g)) {
        members.push_back(i);
        if (!first) first = &runs[i];
      }
    groups.push_back({{"id", gid(static_cast<int>(g))},
                      {"label", labels[g]},
                      {"friction", first->friction},
                      {"repulsion", first->repulsion},
                      {"debye_length", first->repulsion ? json(first->debye_length) : json(nullptr)},
                      {"radii", first->radii},
                      {"asperities", first->asperities},
                      {"fluid_model", first->fluid_model},
                      {"boundary", first->boundary},
                      {"lubrication", first->lubrication},
                      {"runs", members}});
  }

  // --- KD fits (Eq. 51): per group and rate ratio, over >= 2 distinct phi. -------------------
  KdFitOptions kd;
  kd.fix_C = o.fix_C;
  kd.fix_lambda = o.fix_lambda;
  json fits = json::array();
  std::map<std::string, std::pair<double, std::string>> fitted_phi_j;  // base label + mu -> (phi_j, group)
  for (size_t g = 0; g < labels.size(); ++g) {
    std::vector<std::vector<size_t>> buckets;  // by rate ratio (none for non-repulsive runs)
    for (size_t i = 0; i < runs.size(); ++i) {
      if (group_of[i] != static_cast<int>(g)) continue;
      const auto& x = runs[i].rate_ratio;
      auto it = std::find_if(buckets.begin(), buckets.end(), [&](const std::vector<size_t>& b) {
        const auto& y = runs[b[0]].rate_ratio;
        return (!x && !y) || (x && y && close(*x, *y, 1e-6));
      });
      if (it == buckets.end()) buckets.push_back({i});
      else it->push_back(i);
    }
    for (const auto& b : buckets) {
      std::vector<double> phis;
      for (size_t i : b) phis.push_back(runs[i].phi);
      std::sort(phis.begin(), phis.end());
      phis.erase(std::unique(phis.begin(), phis.end(), [](double p, double q) { return close(p, q, 1e-9); }),
                 phis.end());
      if (phis.size() < 2) continue;  // a rate sweep at one phi: no phi_j from Eq. (51)
      std::vector<KdPoint> pts;
      json points = json::array();
      for (size_t i : b) {
        pts.push_back({runs[i].phi, runs[i].eta_r, runs[i].eta_r_err});
        points.push_back({{"run", i}, {"phi", runs[i].phi}, {"eta_r", runs[i].eta_r},
                          {"eta_r_err", runs[i].eta_r_err}});
      }
      json f = {{"group", gid(static_cast<int>(g))},
                {"rate_ratio", num_or_null(runs[b[0]].rate_ratio)},
                {"n_points", pts.size()},
                {"points", points}};
      try {
        const KdFit r = fit_krieger_dougherty(pts, kd);
        f["C"] = parameter_json(r.C);
        f["lambda"] = parameter_json(r.lambda);
        f["phi_j"] = parameter_json(r.phi_j);
        f["chi2"] = r.chi2;
        f["dof"] = r.dof;
        f["reduced_chi2"] = num_or_null(r.reduced_chi2);
        f["weighted"] = r.weighted;
        f["covariance_scaled"] = r.covariance_scaled;
        f["ci_quantile"] = num_or_null(r.ci_quantile);
        f["converged"] = r.converged;
        f["error"] = nullptr;
        const RunRecord& r0 = runs[b[0]];
        if (!r0.repulsion) {
          const std::string k = base_label(r0) + fmt::format(" mu={:g}", r0.friction);
          if (!fitted_phi_j.count(k)) fitted_phi_j[k] = {r.phi_j.value, gid(static_cast<int>(g))};
        }
      } catch (const InputError& e) {
        f["error"] = e.what();
      }
      fits.push_back(f);
    }
  }

  // --- the apparent-particle model, per repulsive run -----------------------------------------
  json rows = json::array();
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = runs[i];
    json row = {{"dir", r.dir.string()},
                {"name", r.name},
                {"group", gid(group_of[i])},
                {"phi", r.phi},
                {"eta_r", r.eta_r},
                {"eta_r_err", r.eta_r_err},
                {"eta_r_wall", num_or_null(r.eta_r_wall)},
                {"contributions", r.contributions},
                {"contributions_err", r.contributions_err},
                {"shear_rate", r.shear_rate},
                {"friction", r.friction},
                {"repulsion", r.repulsion},
                {"debye_length", r.repulsion ? json(r.debye_length) : json(nullptr)},
                {"a", r.a()},
                {"delta", r.delta()},
                {"h_bar", num_or_null(r.h_bar)}};
    for (const char* k : {"rate_ratio", "F0", "gamma_dot_star", "regime", "phi_j", "phi_j_source", "H_eq55",
                          "H", "H_source", "alpha", "phi_j_star", "lambda", "lambda_err", "F_d", "k_R"})
      row[k] = nullptr;
    row["notes"] = json::array();
    auto note = [&row](std::string s) { row["notes"].push_back(std::move(s)); };
    if (!r.repulsion) {
      rows.push_back(row);
      continue;
    }
    if (!r.h_bar) note("h_bar not measured (summary.json h_bar is null): alpha of Eq. (62) not available");
    const double a = r.a(), delta = r.delta(), phi_box = r.phi_case > 0 ? r.phi_case : r.phi;
    // Eq. (52): gamma-dot* from F0 (given, or the F0 that the case's rate ratio set).
    std::optional<double> F0 = r.F0;
    if (!F0 && r.case_rate_ratio)
      F0 = repulsive_force_for_rate_ratio(*r.case_rate_ratio, r.shear_rate, r.viscosity, a, phi_box);
    std::optional<double> gds = F0 ? std::optional(repulsive_rate_scale(*F0, r.viscosity, a, phi_box)) : std::nullopt;
    std::optional<double> x = r.rate_ratio;
    if (!x && gds) x = r.shear_rate / *gds;
    if (!gds && x) gds = r.shear_rate / *x;
    if (!F0 && gds) F0 = repulsive_force_for_rate_ratio(*x, r.shear_rate, r.viscosity, a, phi_box);
    row["rate_ratio"] = num_or_null(x);
    row["F0"] = num_or_null(F0);
    row["gamma_dot_star"] = num_or_null(gds);
    if (!x || !(*x > 0)) {
      note("no rate ratio (neither summary.json rate_ratio nor repulsion.force/rate_ratio in case.toml)");
      rows.push_back(row);
      continue;
    }
    // Sec. VI.B.3: phi_j per regime.
    JammingRegimes reg;
    reg.frictionless_below = o.frictionless_below;
    reg.frictional_above = o.frictional_above;
    std::string src_lo = "paper (Fig. 4)", src_hi = "paper (Fig. 4)";
    if (o.phi_j_frictionless) { reg.phi_j_frictionless = *o.phi_j_frictionless; src_lo = "option"; }
    else if (auto it = fitted_phi_j.find(base_label(r) + " mu=0"); it != fitted_phi_j.end()) {
      reg.phi_j_frictionless = it->second.first;
      src_lo = "fit " + it->second.second;
    }
    if (o.phi_j_frictional) { reg.phi_j_frictional = *o.phi_j_frictional; src_hi = "option"; }
    else if (auto it = fitted_phi_j.find(base_label(r) + fmt::format(" mu={:g}", r.friction));
             it != fitted_phi_j.end()) {
      reg.phi_j_frictional = it->second.first;
      src_hi = "fit " + it->second.second;
    }
    validate(reg);
    const RateRegime regime = rate_regime(*x, reg);
    const double phi_j = regime_jamming_fraction(*x, reg);
    row["regime"] = to_string(regime);
    row["phi_j"] = phi_j;
    row["phi_j_source"] = regime == RateRegime::Frictionless   ? "frictionless: " + src_lo
                          : regime == RateRegime::Frictional ? "frictional: " + src_hi
                                                             : "ln-interpolated: " + src_lo + " / " + src_hi;
    // Eqs. (55)/(62): H; the measured h-bar (Eq. 61) when there is one (as the paper does).
    const double H_model = equilibrium_separation(*x, r.debye_length, delta, o.alpha);
    row["H_eq55"] = H_model;
    double H = H_model;
    std::string H_source = o.alpha == 1.0 ? "eq55" : fmt::format("eq62 (alpha = {:g})", o.alpha);
    if (r.h_bar) {
      H = *r.h_bar;
      H_source = "h_bar";
      if (*x < kAlphaRateRatioBelow) row["alpha"] = separation_alpha(*r.h_bar, *x, r.debye_length, delta);
      else note("alpha of Eq. (62) undefined for rate_ratio >= 1 (ln(gamma*/gamma) <= 0; 1 - 1e-6 counts as 1)");
    } else if (H < delta) {
      H = delta;
      H_source += ", clamped at delta (x > 1: in contact)";
    }
    row["H"] = H;
    row["H_source"] = H_source;
    // Eq. (56), Eq. (57) with C fixed (the paper: C = 1), Eq. (66).
    const double phi_j_star = apparent_jamming_fraction(phi_j, H, a);
    row["phi_j_star"] = phi_j_star;
    const double C = o.fix_C.value_or(1.0);
    if (r.phi < phi_j_star && r.eta_r > 0) {
      const Eq57Lambda l = kd_exponent_eq57(r.eta_r, r.eta_r_err, r.phi, phi_j_star, C);
      row["lambda"] = l.lambda;
      row["lambda_err"] = l.lambda_error;
    } else {
      note(fmt::format("lambda of Eq. (57) undefined: phi = {:g} >= phi_j* = {:g}", r.phi, phi_j_star));
    }
    const double Fd = drag_force_scale(r.viscosity, a, r.shear_rate, phi_box);
    row["F_d"] = Fd;
    row["k_R"] = apparent_spring_constant(Fd, r.debye_length);
    rows.push_back(row);
  }

  // --- rate sweeps: repulsive runs of one group at one phi, by rate ratio (Fig. 5, 7, 8). ------
  json sweeps = json::array();
  for (size_t g = 0; g < labels.size(); ++g) {
    std::vector<std::vector<size_t>> buckets;
    for (size_t i = 0; i < runs.size(); ++i) {
      if (group_of[i] != static_cast<int>(g) || !runs[i].repulsion || rows[i]["rate_ratio"].is_null()) continue;
      auto it = std::find_if(buckets.begin(), buckets.end(),
                             [&](const std::vector<size_t>& b) { return close(runs[b[0]].phi, runs[i].phi, 1e-9); });
      if (it == buckets.end()) buckets.push_back({i});
      else it->push_back(i);
    }
    for (auto& b : buckets) {
      std::sort(b.begin(), b.end(), [&](size_t p, size_t q) {
        return rows[p]["rate_ratio"].get<double>() < rows[q]["rate_ratio"].get<double>();
      });
      sweeps.push_back({{"group", gid(static_cast<int>(g))}, {"phi", runs[b[0]].phi}, {"runs", b}});
    }
  }

  report["settings"] = {{"fix_C", num_or_null(o.fix_C)},
                        {"fix_lambda", num_or_null(o.fix_lambda)},
                        {"phi_j_frictionless", num_or_null(o.phi_j_frictionless)},
                        {"phi_j_frictional", num_or_null(o.phi_j_frictional)},
                        {"frictionless_below", o.frictionless_below},
                        {"frictional_above", o.frictional_above},
                        {"alpha", o.alpha},
                        {"confidence", 0.95}};
  report["groups"] = groups;
  report["runs"] = rows;
  report["kd_fits"] = fits;
  report["rate_sweeps"] = sweeps;
  return report;
}

std::string format_analysis_table(const json& rep) {
  std::ostringstream s;
  auto g = [](const json& v, const char* fmt_spec = "{:.4g}") {
    return v.is_number() ? fmt::format(fmt::runtime(fmt_spec), v.get<double>()) : std::string("-");
  };
  s << "groups:\n";
  for (const auto& gr : rep["groups"])
    s << fmt::format("  {:<4} {} ({} runs)\n", gr["id"].get<std::string>(), gr["label"].get<std::string>(),
                     gr["runs"].size());
  s << "\nruns:\n";
  s << fmt::format("  {:<28} {:<4} {:>6} {:>9} {:>18} {:<13} {:>7} {:>6} {:>7} {:>7} {:>10}\n", "run", "grp", "phi",
                   "x=gd/gd*", "eta_r +- err", "regime", "H/lD", "phi_j", "phi_j*", "lambda", "k_R (N/m)");
  // Rows sorted by group, phi, rate ratio (the JSON keeps the input order).
  std::vector<const json*> sorted;
  for (const auto& r : rep["runs"]) sorted.push_back(&r);
  auto num = [](const json& v) { return v.is_number() ? v.get<double>() : 0.0; };
  std::stable_sort(sorted.begin(), sorted.end(), [&](const json* p, const json* q) {
    const auto gp = std::stoi((*p)["group"].get<std::string>().substr(1)),
               gq = std::stoi((*q)["group"].get<std::string>().substr(1));
    if (gp != gq) return gp < gq;
    if (num((*p)["phi"]) != num((*q)["phi"])) return num((*p)["phi"]) < num((*q)["phi"]);
    return num((*p)["rate_ratio"]) < num((*q)["rate_ratio"]);
  });
  std::vector<std::pair<std::string, int>> notes;
  for (const json* rp : sorted) {
    const json& r = *rp;
    for (const auto& n : r["notes"]) {
      const std::string t = n.get<std::string>();
      auto it = std::find_if(notes.begin(), notes.end(), [&](const auto& e) { return e.first == t; });
      if (it == notes.end()) notes.push_back({t, 1});
      else ++it->second;
    }
    std::string name = r["dir"].get<std::string>();
    if (name.size() > 28) name = "..." + name.substr(name.size() - 25);
    std::string hl = "-";
    if (r["H"].is_number() && r["debye_length"].is_number())
      hl = fmt::format("{:.3g}", r["H"].get<double>() / r["debye_length"].get<double>());
    s << fmt::format("  {:<28} {:<4} {:>6} {:>9} {:>18} {:<13} {:>7} {:>6} {:>7} {:>7} {:>10}\n", name,
                     r["group"].get<std::string>(), g(r["phi"]), g(r["rate_ratio"], "{:.3g}"),
                     g(r["eta_r"]) + " +- " + g(r["eta_r_err"], "{:.2g}"),
                     r["regime"].is_string() ? r["regime"].get<std::string>() : "-", hl, g(r["phi_j"], "{:.3f}"),
                     g(r["phi_j_star"], "{:.4f}"), g(r["lambda"], "{:.3f}"), g(r["k_R"], "{:.3g}"));
  }
  if (!notes.empty()) {
    s << "notes:\n";
    for (const auto& [t, k] : notes) s << fmt::format("  {} ({} run{})\n", t, k, k == 1 ? "" : "s");
  }
  s << "\nKrieger-Dougherty fits, Eq. (51) (95% intervals; * = fixed):\n";
  if (rep["kd_fits"].empty()) s << "  none (a fit needs >= 2 volume fractions in one group at one rate ratio)\n";
  for (const auto& f : rep["kd_fits"]) {
    s << fmt::format("  {} rate ratio {} ({} points): ", f["group"].get<std::string>(), g(f["rate_ratio"], "{:.3g}"),
                     f["n_points"].get<int>());
    if (f["error"].is_string()) {
      s << "not fitted: " << f["error"].get<std::string>() << "\n";
      continue;
    }
    for (const char* p : {"C", "lambda", "phi_j"}) {
      const auto& q = f[p];
      if (q["fixed"].get<bool>()) s << fmt::format("{} = {:g}*  ", p, q["value"].get<double>());
      else
        s << fmt::format("{} = {:.4g} +- {} [{}, {}]  ", p, q["value"].get<double>(), g(q["std_error"], "{:.2g}"),
                         g(q["ci95"][0]), g(q["ci95"][1]));
    }
    s << fmt::format("chi2/dof = {}/{}{}{}\n", g(f["chi2"], "{:.3g}"), f["dof"].get<int>(),
                     f["weighted"].get<bool>() ? "" : " (unit weights: errors missing)",
                     f["covariance_scaled"].get<bool>() ? " (errors scaled by reduced chi2)" : "");
  }
  return s.str();
}

}  // namespace slurry
