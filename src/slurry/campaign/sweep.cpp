#include "slurry/campaign/sweep.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "slurry/analysis/scales.hpp"
#include "slurry/core/toml_describe.hpp"
#include "slurry/core/error.hpp"

namespace slurry {
namespace fs = std::filesystem;
namespace {

const char* kFileShape =
    "a sweep file holds base = \"case.toml\" (or a [base] table of case keys), a [sweep] table of lists "
    "(\"particles.volume_fraction\" = [0.40, 0.45]) with an optional mode = \"product\" | \"zip\", and an "
    "optional output = \"folder\"";


std::string quote_toml(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') out += {'\\', ch};
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\u{:04x}", u);
    else out += ch;
  }
  return out + "\"";
}

// A float as TOML text that reads back to the same double and stays a float.
std::string float_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

// A value of the sweep file as the TOML text `--set key=TEXT` takes.
std::string toml_text(const toml::node& n, const std::string& key) {
  if (const auto* s = n.as_string()) return quote_toml(s->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return float_text(f->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k)
      out += (k ? ", " : "") + toml_text(*a->get(k), fmt::format("{}[{}]", key, k));
    return out + "]";
  }
  throw InputError(key, describe(n), "expected a number, a string, true/false or a list of them");
}

// Keeps [A-Za-z0-9.+-]; a space before a letter goes ("5 um" -> "5um"), other runs become "_".
std::string sanitize(const std::string& s) {
  std::string out;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const char ch = s[k];
    if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '+' || ch == '-') {
      out += ch;
    } else if (ch == ' ' && k + 1 < s.size() && std::isalpha(static_cast<unsigned char>(s[k + 1])) && !out.empty() &&
               std::isdigit(static_cast<unsigned char>(out.back()))) {
      continue;
    } else if (!out.empty() && out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.empty() ? "x" : out;
}

// The label of a value in run names: numbers as short as they read back, strings sanitised,
// booleans on/off, lists joined by "-".
std::string label_of(const toml::node& n) {
  if (const auto* s = n.as_string()) {
    // A file path (a packing file) is named by its file name: "data/pack_1.txt" -> "pack_1".
    const std::string& t = s->get();
    if (t.find('/') != std::string::npos && t.find(' ') == std::string::npos && !fs::path(t).stem().empty())
      return sanitize(fs::path(t).stem().string());
    return sanitize(t);
  }
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return sanitize(fmt::format("{}", f->get()));
  if (const auto* b = n.as_boolean()) return b->get() ? "on" : "off";
  if (const auto* a = n.as_array()) {
    std::string out;
    for (std::size_t k = 0; k < a->size(); ++k) out += (k ? "-" : "") + label_of(*a->get(k));
    return out;
  }
  return "x";
}

// Short prefixes in the paper's symbols for the keys one usually sweeps; others use the key.
std::string short_name_of(const std::string& key) {
  static const std::map<std::string, std::string> names = {
      {"particles.volume_fraction", "phi"}, {"particles.friction", "mu"},     {"repulsion.rate_ratio", "rate"},
      {"repulsion.force", "F0"},            {"repulsion.debye_length", "debye"}, {"repulsion.enabled", "rep"},
      {"lubrication.enabled", "lub"},       {"domain.shear_rate", "gd"},      {"domain.wall_velocity", "U"},
      {"particles.restitution", "e"},       {"particles.radii", "a"},         {"fluid.viscosity", "eta"},
      {"particles.time_step", "dt"},        {"fluid.model", "fluid"},         {"domain.boundary", "boundary"}};
  if (auto it = names.find(key); it != names.end()) return it->second;
  return key.substr(key.rfind('.') + 1);
}

struct Entry {
  std::string key;
  const toml::node* node;
};

// The [sweep] entries, dotted keys flattened ("particles.friction" = [...], particles.friction =
// [...] and [sweep.particles] friction = [...] are the same), in the order of the file.
void flatten(const toml::table& t, const std::string& prefix, std::vector<Entry>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) flatten(*sub, key, out);
    else out.push_back({key, &node});
  }
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

}  // namespace

SweepSpec parse_sweep_text(const std::string& text, const fs::path& file) {
  toml::table root;
  try {
    root = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw InputError(file.string(), fmt::format("line {}, column {}", src.begin.line, src.begin.column),
                     std::string("not valid TOML: ") + std::string(e.description()));
  }
  SweepSpec spec;
  spec.file = file;
  spec.output = (fs::path("out") / file.stem()).string();
  bool have_base = false;
  const toml::table* sweep = nullptr;
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key == "base") {
      have_base = true;
      if (const auto* s = node.as_string()) {
        fs::path p(s->get());
        if (p.is_relative()) p = file.parent_path() / p;
        std::error_code ec;
        if (!fs::is_regular_file(p, ec))
          throw InputError("base", quote_toml(s->get()),
                           fmt::format("no such case file ({}); a relative path is read from the sweep file's folder",
                                       p.string()));
        spec.base = p;
      } else if (const auto* t = node.as_table()) {
        for (const auto& [sec, sec_node] : *t) {
          const std::string section(sec.str());
          const auto* st = sec_node.as_table();
          if (!st)
            throw InputError("base." + section, describe(sec_node),
                             "[base] holds the sections of a case file ([base.particles] friction = 0, ...)");
          for (const auto& [kk, vn] : *st) {
            const std::string full = section + "." + std::string(kk.str());
            spec.base_overrides.push_back(full + "=" + toml_text(vn, "base." + full));
          }
        }
      } else {
        throw InputError("base", describe(node), "expected a case file path (\"case.toml\") or a [base] table");
      }
    } else if (key == "sweep") {
      sweep = node.as_table();
      if (!sweep) throw InputError("sweep", describe(node), "expected a [sweep] table of lists");
    } else if (key == "output") {
      if (!node.is_string()) throw InputError("output", describe(node), "expected a folder path (a string)");
      spec.output = *node.value<std::string>();
    } else {
      throw InputError(key, describe(node), std::string("unknown top-level key; ") + kFileShape);
    }
  }
  if (!have_base) throw InputError("base", "missing", kFileShape);
  if (!sweep) throw InputError("[sweep]", "missing", kFileShape);

  std::vector<Entry> entries;
  flatten(*sweep, "", entries);
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    const auto &sa = a.node->source().begin, &sb = b.node->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  for (const auto& e : entries) {
    const std::string where = "[sweep] " + e.key;
    if (e.key == "mode") {
      const auto m = e.node->value<std::string>();
      if (!e.node->is_string() || (*m != "product" && *m != "zip"))
        throw InputError(where, describe(*e.node),
                         "expected \"product\" (every combination, the default) or \"zip\" (the lists paired "
                         "element by element)");
      spec.zip = *m == "zip";
      continue;
    }
    if (e.key.find('.') == std::string::npos)
      throw InputError(where, describe(*e.node), "expected a case key section.key, e.g. \"particles.friction\"");
    if (e.key == "run.output" || e.key == "run.name")
      throw InputError(where, describe(*e.node), "set by the sweep (each run goes to OUT/runs/<name>); not sweepable");
    const auto* arr = e.node->as_array();
    if (!arr)
      throw InputError(where, describe(*e.node),
                       "expected a list of values, e.g. [0.40, 0.45]; a single value belongs in the base case");
    if (arr->empty()) throw InputError(where, "[]", "expected at least one value");
    SweepAxis axis;
    axis.key = e.key;
    for (std::size_t k = 0; k < arr->size(); ++k) {
      axis.values.push_back(toml_text(*arr->get(k), fmt::format("{}[{}]", where, k)));
      axis.labels.push_back(label_of(*arr->get(k)));
    }
    spec.axes.push_back(std::move(axis));
  }
  if (spec.axes.empty())
    throw InputError("[sweep]", "no lists", "expected at least one list, e.g. \"particles.volume_fraction\" = [0.40, 0.45]");

  // Short names: the paper's symbols, or the key's last part; the whole key where two clash.
  for (auto& a : spec.axes) a.short_name = short_name_of(a.key);
  for (auto& a : spec.axes) {
    const auto same = std::count_if(spec.axes.begin(), spec.axes.end(),
                                    [&](const SweepAxis& b) { return short_name_of(b.key) == short_name_of(a.key); });
    if (same > 1) {
      a.short_name = a.key;
      std::replace(a.short_name.begin(), a.short_name.end(), '.', '-');
    }
  }
  if (spec.zip) {
    for (const auto& a : spec.axes)
      if (a.values.size() != spec.axes.front().values.size())
        throw InputError("[sweep] " + a.key, fmt::format("{} values", a.values.size()),
                         fmt::format("mode = \"zip\" pairs the lists element by element: every list needs as many "
                                     "values as {} ({})",
                                     spec.axes.front().key, spec.axes.front().values.size()));
  }
  return spec;
}

SweepSpec parse_sweep_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError("sweep", quote_toml(file.string()), "no such sweep file; expected the path of a TOML sweep file");
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_sweep_text(ss.str(), file);
}

std::string sweep_run_name(const std::vector<SweepAxis>& axes, const std::vector<std::size_t>& index) {
  std::string name;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const std::string& label = axes[k].labels[index[k]];
    const bool numeric = !label.empty() && (std::isdigit(static_cast<unsigned char>(label[0])) || label[0] == '.' ||
                                            ((label[0] == '-' || label[0] == '+') && label.size() > 1 &&
                                             std::isdigit(static_cast<unsigned char>(label[1]))));
    name += (k ? "_" : "") + axes[k].short_name + (numeric ? "" : "-") + label;
  }
  return name;
}

std::vector<SweepRun> expand_sweep(const SweepSpec& spec, bool force) {
  Case base;
  try {
    base = spec.base ? load_case(spec.base->string(), {}) : apply_overrides(Case{}, spec.base_overrides);
  } catch (const InputError& e) {
    throw InputError(e.key(), e.value(),
                     e.allowed() + (spec.base ? " (the sweep's base case " + spec.base->string() + ")"
                                              : std::string(" (the sweep's [base] table)")));
  }

  std::vector<std::vector<std::size_t>> indices;
  if (spec.zip) {
    for (std::size_t i = 0; i < spec.axes.front().values.size(); ++i)
      indices.emplace_back(spec.axes.size(), i);
  } else {
    std::vector<std::size_t> idx(spec.axes.size(), 0);
    for (;;) {
      indices.push_back(idx);
      std::size_t k = spec.axes.size();
      while (k > 0 && ++idx[k - 1] == spec.axes[k - 1].values.size()) idx[--k] = 0;  // last key fastest
      if (k == 0) break;
    }
  }

  std::vector<SweepRun> runs;
  std::map<std::string, std::string> seen;  // name -> overrides
  for (const auto& idx : indices) {
    SweepRun r;
    r.name = sweep_run_name(spec.axes, idx);
    for (std::size_t k = 0; k < spec.axes.size(); ++k) {
      r.values.push_back(spec.axes[k].values[idx[k]]);
      r.overrides.push_back(spec.axes[k].key + "=" + spec.axes[k].values[idx[k]]);
    }
    const std::string what = join(r.overrides, " ");
    if (auto it = seen.find(r.name); it != seen.end())
      throw InputError("[sweep]", what,
                       fmt::format("gives the same run name {} as {}: a value appears twice in a list", r.name,
                                   it->second));
    seen[r.name] = what;
    try {
      r.c = apply_overrides(base, r.overrides);
      r.c.run.name = r.name;
      check_time_step(r.c, compute_scales(r.c), force);
    } catch (const InputError& e) {
      throw InputError(e.key(), e.value(), e.allowed() + fmt::format(" (sweep run {}: {})", r.name, what));
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

const char* to_string(RunState s) {
  switch (s) {
    case RunState::New: return "new";
    case RunState::Partial: return "partial";
    case RunState::Done: return "done";
    case RunState::Changed: return "changed";
    case RunState::Extend: return "extend";
  }
  return "?";
}

std::optional<fs::path> find_checkpoint(const fs::path& run_dir) {
  std::error_code ec;
  if (fs::is_regular_file(run_dir / "checkpoint.h5", ec)) return run_dir / "checkpoint.h5";
  if (fs::is_directory(run_dir / "checkpoint", ec) && !fs::is_empty(run_dir / "checkpoint", ec))
    return run_dir / "checkpoint";
  return std::nullopt;
}

namespace {

// The case as compared between a run folder and the sweep: everything that can change its
// results, i.e. all but the output folder, the checkpoint interval and the VTK frames.
std::string comparable(Case c) {
  const Case d{};
  c.run.output.clear();
  c.output.checkpoint_every = d.output.checkpoint_every;
  c.domain.decomposition = d.domain.decomposition;  // how a run is cut among ranks, not what it is
  c.fluid.partition = d.fluid.partition;
  c.output.vtk = d.output.vtk;
  c.output.vtk_every = d.output.vtk_every;
  return to_toml(c);
}

// "particles.friction: 0.0 in the folder, 1.0 in the sweep" for the first differing line.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb, section;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(sa, la)), gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return "";
    if (ga && la.size() > 2 && la.front() == '[') section = la.substr(1, la.size() - 2);
    if (ga != gb || la != lb) {
      const auto key = [&](const std::string& l) { return l.substr(0, l.find(" = ")); };
      const auto val = [&](const std::string& l) {
        const auto p = l.find(" = ");
        return p == std::string::npos ? l : l.substr(p + 3);
      };
      return fmt::format("{}.{}: {} in the folder's case.toml, {} in the sweep", section, key(ga ? la : lb),
                         ga ? val(la) : "(none)", gb ? val(lb) : "(none)");
    }
  }
}

}  // namespace

RunState run_state(const fs::path& run_dir, const Case& c, std::string* difference) {
  std::error_code ec;
  const bool summary = fs::is_regular_file(run_dir / "summary.json", ec);
  const bool checkpoint = find_checkpoint(run_dir).has_value();
  if (!summary && !checkpoint) return RunState::New;
  const fs::path file = run_dir / "case.toml";
  Case folder_case;
  try {
    if (!fs::is_regular_file(file, ec)) throw InputError("case.toml", "missing", "");
    folder_case = load_case(file.string(), {});
  } catch (const InputError& e) {
    if (difference) *difference = fmt::format("its case.toml cannot be read ({})", e.what());
    return RunState::Changed;
  }
  const std::string old = comparable(folder_case);
  const std::string now = comparable(c);
  if (old != now) {
    if (difference) *difference = first_difference(old, now);
    // Only a longer run.strain: the same trajectory continued from the checkpoint (the averaging
    // window, from run.average_from, grows; `slurry run --restart` accepts this change). With it,
    // run.average_from may move to the old end or later: the continued run averages over a new
    // window that lies wholly after the old run (a slow transient discarded).
    Case longer = folder_case;
    longer.run.strain = c.run.strain;
    if (c.run.average_from >= folder_case.run.strain) longer.run.average_from = c.run.average_from;
    if (checkpoint && c.run.strain > folder_case.run.strain && comparable(longer) == now) return RunState::Extend;
    return RunState::Changed;
  }
  return summary ? RunState::Done : RunState::Partial;
}

namespace {

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

// A CSV cell of a varied value: strings without their quotes, everything else as TOML text.
std::string value_cell(const std::string& toml) {
  if (toml.size() >= 2 && toml.front() == '"' && toml.back() == '"' && toml.find('\\') == std::string::npos)
    return csv_cell(toml.substr(1, toml.size() - 2));
  return csv_cell(toml);
}

std::string number_cell(const nlohmann::json& j) {
  if (j.is_number_integer() || j.is_number_unsigned()) return j.dump();
  if (j.is_number()) return fmt::format("{}", j.get<double>());
  return "";  // null (no error bar, no repulsion) or absent
}

nlohmann::json at(const nlohmann::json& j, const std::string& a, const std::string& b = "") {
  if (!j.is_object() || !j.contains(a)) return nullptr;
  if (b.empty()) return j[a];
  return j[a].is_object() && j[a].contains(b) ? j[a][b] : nlohmann::json(nullptr);
}

}  // namespace

std::string sweep_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRow>& rows) {
  static const char* contributions[] = {"fluid", "lubrication", "contact", "repulsion"};
  std::string out = "name";
  for (const auto& a : axes) out += "," + csv_cell(a.key);
  out += ",status,exit_code,eta_r,eta_r_err";
  for (const char* c : contributions) out += fmt::format(",eta_{0},eta_{0}_err", c);
  out += ",eta_r_wall,eta_r_wall_err,eta_r_wall_bottom,eta_r_wall_bottom_err,eta_r_field,eta_r_field_err,"
         "eta_r_first_half,eta_r_first_half_err,eta_r_second_half,eta_r_second_half_err,h_bar,lubrication_alternation,rate_ratio,phi,"
         "n_particles,wall_seconds,dir\n";
  for (const auto& r : rows) {
    out += csv_cell(r.run->name);
    for (const auto& v : r.run->values) out += "," + value_cell(v);
    out += "," + r.status + "," + (r.exit_code ? std::to_string(*r.exit_code) : "");
    const auto& s = r.summary;
    out += "," + number_cell(at(s, "eta_r")) + "," + number_cell(at(s, "eta_r_err"));
    for (const char* c : contributions)
      out += "," + number_cell(at(s, "contributions", c)) + "," + number_cell(at(s, "contributions_err", c));
    for (const char* f : {"eta_r_wall", "eta_r_wall_err", "eta_r_wall_bottom", "eta_r_wall_bottom_err", "eta_r_field",
                          "eta_r_field_err", "eta_r_first_half", "eta_r_first_half_err", "eta_r_second_half",
                          "eta_r_second_half_err", "h_bar", "lubrication_alternation", "rate_ratio", "phi", "n_particles",
                          "wall_seconds"})
      out += "," + number_cell(at(s, f));
    out += "," + csv_cell("runs/" + r.run->name) + "\n";
  }
  return out;
}

}  // namespace slurry
