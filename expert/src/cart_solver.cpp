#include "xacktr/expert/cart_solver.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <deque>
#include <map>
#include <set>

#include "xacktr/core/error.h"
#include "xacktr/expert/plane_codec.h"

namespace xacktr::expert {
namespace {

using CellKey = std::vector<std::int64_t>;

struct Cell {
  std::vector<std::uint8_t> actions;  // from reset to this cell
  double score = 0.0;                 // return collected on the way
  std::int64_t room = 0;
  std::int64_t lives = 0;
  std::uint32_t snapshot_bytes = 0;
  std::vector<std::uint8_t> snapshot;  // compressed snapshot of the dynamics env
  std::uint32_t chosen = 0;
};

// A state reached during an exploration, archived once it survived survive_steps more steps.
struct Pending {
  int step = 0;  // 1-based step of the exploration that reached it
  CellKey key;
  double score = 0.0;
  std::size_t length = 0;  // prefix length of the exploration's action list
  std::int64_t room = 0;
  std::int64_t lives = 0;
  std::vector<std::uint8_t> snapshot;  // raw; empty when the archive had a better way already
};

std::int64_t floor_div(std::int64_t v, std::int64_t d) { return v >= 0 ? v / d : -((-v + d - 1) / d); }

bool better(double score, std::size_t length, const Cell& than) {
  return score > than.score || (score == than.score && length < than.actions.size());
}

int required_info(const emu::EnvSpec& spec, const std::string& name) {
  const int i = emu::info_index(spec, name);
  if (i < 0) throw_invalid_argument("cart solver: env '" + spec.name + "' has no info '" + name + "'");
  return i;
}

}  // namespace

emu::PreprocessConfig dynamics_only(const emu::PreprocessConfig& config) {
  emu::PreprocessConfig c = config;
  c.max_pool = false;
  c.grayscale = false;
  c.mask_hud = false;
  c.mask.reset();
  c.width = 0;
  c.height = 0;
  c.frame_stack = 1;
  return c;
}

CartSolver::CartSolver(const DatasetMeta& meta, CartSolverOptions options, const EnvMaker& maker)
    : options_(std::move(options)) {
  if (options_.cell.empty()) throw_invalid_argument("cart solver: the cell needs at least one info dimension");
  for (const auto& d : options_.cell) {
    if (d.divisor < 1) throw_invalid_argument("cart solver: cell divisor of '" + d.info_name + "' must be >= 1");
  }
  if (options_.max_iterations < 1 || options_.max_search_steps < 1 || options_.explore_steps < 1 ||
      options_.survive_steps < 0 || !(options_.repeat_action_prob >= 0.0 && options_.repeat_action_prob < 1.0) ||
      !(options_.score_decay > 0.0 && options_.score_decay <= 1.0) || !(options_.room_weight >= 0.0) ||
      std::isnan(options_.target_score)) {
    throw_invalid_argument("cart solver: bad options");
  }
  std::unique_ptr<emu::Env> core =
      maker ? maker(meta.env_name, meta.env_options) : emu::make_env(meta.env_name, meta.env_options);
  if (core->content_hash() != meta.content_hash) {
    throw_invalid_argument("cart solver: env '" + meta.env_name + "' is not the dataset's content (content hash)");
  }
  env_ = emu::make_preprocessed(std::move(core), dynamics_only(meta.preprocess));
  const auto num_actions = static_cast<int>(env_->spec().action_names.size());
  if (options_.actions.empty()) {
    for (int a = 0; a < num_actions; ++a) options_.actions.push_back(a);
  }
  for (const int a : options_.actions) {
    if (a < 0 || a >= num_actions) {
      throw_invalid_argument("cart solver: action " + std::to_string(a) + " out of range 0.." +
                             std::to_string(num_actions - 1));
    }
  }
}

CartSolver::~CartSolver() = default;

std::optional<std::vector<int>> CartSolver::plan(emu::Env& env, std::uint64_t seed, Rng& rng) {
  stats_ = {};
  if (env.spec().action_names.size() != env_->spec().action_names.size() ||
      env.content_hash() != env_->content_hash()) {
    throw_invalid_argument("cart solver: plan() on an env that is not the solver's dataset env");
  }
  emu::Env& e = *env_;
  const emu::EnvSpec& spec = e.spec();
  std::vector<std::size_t> index;
  for (const auto& d : options_.cell) index.push_back(static_cast<std::size_t>(required_info(spec, d.info_name)));
  const int room_index = options_.room_info.empty() ? -1 : required_info(spec, options_.room_info);
  const int lives_index = options_.lives_info.empty() ? -1 : required_info(spec, options_.lives_info);
  const auto info_at = [&](int i) -> std::int64_t { return i < 0 ? 0 : e.info()[static_cast<std::size_t>(i)]; };
  const auto key_of = [&] {
    CellKey key(index.size());
    const auto info = e.info();
    for (std::size_t k = 0; k < index.size(); ++k) key[k] = floor_div(info[index[k]], options_.cell[k].divisor);
    return key;
  };

  e.reset(seed);
  std::map<CellKey, Cell> archive;
  std::map<double, int, std::greater<>> score_counts;  // distinct archived scores, best first
  std::map<std::int64_t, int> room_counts;             // cells per room
  std::vector<std::uint8_t> blob;
  const auto compress_into = [&](const std::vector<std::uint8_t>& raw, Cell& cell) {
    cell.snapshot_bytes = static_cast<std::uint32_t>(raw.size());
    cell.snapshot.clear();
    compress_plane(raw, cell.snapshot);
  };
  const auto archive_cell = [&](Pending& p, const std::vector<std::uint8_t>& actions) {
    auto [it, inserted] = archive.try_emplace(std::move(p.key));
    Cell& cell = it->second;
    if (!inserted) {
      if (!better(p.score, p.length, cell)) return;
      if (--score_counts[cell.score] == 0) score_counts.erase(cell.score);
    } else {
      ++room_counts[p.room];
    }
    ++score_counts[p.score];
    cell.actions.assign(actions.begin(), actions.begin() + static_cast<std::ptrdiff_t>(p.length));
    cell.score = p.score;
    cell.room = p.room;
    cell.lives = p.lives;
    compress_into(p.snapshot, cell);
  };
  {
    Pending start{.step = 0, .key = key_of(), .room = info_at(room_index), .lives = info_at(lives_index)};
    e.snapshot_into(start.snapshot);
    archive_cell(start, {});
  }
  // Finished games (a terminal that is neither a time limit nor a lost life) compete for the plan.
  std::vector<std::uint8_t> finished_actions;
  double finished_score = -std::numeric_limits<double>::infinity();
  std::size_t finished_at_steps = 0;

  std::vector<double> cumulative;
  std::vector<Cell*> cells;
  std::vector<std::uint8_t> actions;
  std::deque<Pending> pending;
  const auto num_choices = static_cast<std::uint64_t>(options_.actions.size());
  const auto random_action = [&] { return options_.actions[static_cast<std::size_t>(rng.uniform_below(num_choices))]; };
  double top_score = 0.0;  // best archived score so far
  bool done = false;
  while (!done && stats_.iterations < options_.max_iterations && stats_.steps < options_.max_search_steps) {
    ++stats_.iterations;
    // Choose a cell with the Rng, by the documented weights.
    std::map<double, double, std::greater<>> score_factor;
    {
      double f = 1.0;
      for (const auto& [score, count] : score_counts) {
        score_factor.emplace(score, f);
        f *= options_.score_decay;
      }
    }
    cumulative.clear();
    cells.clear();
    double total = 0.0;
    for (auto& [key, cell] : archive) {
      double w = score_factor.at(cell.score) / std::sqrt(1.0 + cell.chosen);
      if (room_index >= 0) w *= 1.0 + options_.room_weight / room_counts.at(cell.room);
      total += w;
      cumulative.push_back(total);
      cells.push_back(&cell);
    }
    const double u = rng.uniform_double() * total;
    const auto pick = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin()),
        cells.size() - 1);
    Cell& from = *cells[pick];
    ++from.chosen;
    blob.resize(from.snapshot_bytes);
    decompress_plane(from.snapshot, blob);
    e.restore(blob);
    actions = from.actions;
    double score = from.score;
    std::int64_t lives = from.lives;
    pending.clear();
    int action = random_action();
    for (int s = 1; s <= options_.explore_steps && stats_.steps < options_.max_search_steps; ++s) {
      if (rng.uniform_double() >= options_.repeat_action_prob) action = random_action();
      const emu::StepResult r = e.step(action);
      ++stats_.steps;
      actions.push_back(static_cast<std::uint8_t>(action));
      score += r.reward;
      const std::int64_t now_lives = info_at(lives_index);
      const bool lost = r.life_lost || now_lives < lives;
      lives = now_lives;
      if (lost || (r.terminal && r.truncated)) {
        ++stats_.deaths;
        pending.clear();
        break;
      }
      if (r.terminal) {  // the game ended on its own terms
        if (score > finished_score || (score == finished_score && actions.size() < finished_actions.size())) {
          finished_score = score;
          finished_actions = actions;
          finished_at_steps = stats_.steps;
        }
        pending.clear();
        break;
      }
      Pending p{.step = s,
                .key = key_of(),
                .score = score,
                .length = actions.size(),
                .room = info_at(room_index),
                .lives = lives};
      const auto found = archive.find(p.key);
      if (found == archive.end() || better(score, actions.size(), found->second)) e.snapshot_into(p.snapshot);
      pending.push_back(std::move(p));
      while (!pending.empty() && pending.front().step + options_.survive_steps <= s) {
        if (!pending.front().snapshot.empty()) {
          const double committed = pending.front().score;
          if (committed > top_score) {
            top_score = committed;
            stats_.best_score_at_steps = stats_.steps;
          }
          archive_cell(pending.front(), actions);
          if (committed >= options_.target_score) done = true;
        }
        pending.pop_front();
      }
      if (done) break;
    }
  }

  stats_.cells = archive.size();
  stats_.rooms = room_index >= 0 ? room_counts.size() : 0;
  stats_.target_reached = done;
  const Cell* best = nullptr;
  for (const auto& [key, cell] : archive) {
    if (best == nullptr || better(cell.score, cell.actions.size(), *best)) best = &cell;
  }
  const std::vector<std::uint8_t>* chosen = &best->actions;
  double best_score = best->score;
  if (finished_score > best_score || (finished_score == best_score && finished_actions.size() < chosen->size())) {
    chosen = &finished_actions;
    best_score = finished_score;
  }
  if (chosen == &finished_actions) stats_.best_score_at_steps = finished_at_steps;
  stats_.best_score = best_score;
  stats_.plan_steps = chosen->size();
  if (!(best_score > 0.0) || chosen->empty()) return std::nullopt;
  // Count the rooms along the plan (and check the search's bookkeeping against a plain run).
  e.reset(seed);
  std::set<std::int64_t> rooms{info_at(room_index)};
  double replayed = 0.0;
  for (const std::uint8_t a : *chosen) {
    replayed += e.step(a).reward;
    rooms.insert(info_at(room_index));
  }
  if (replayed != best_score) {
    throw Error(ErrorKind::kInternal, "cart solver: plan of " + spec.name + " seed " + std::to_string(seed) +
                                          " scores " + std::to_string(replayed) + " on a plain run, not " +
                                          std::to_string(best_score));
  }
  stats_.plan_rooms = room_index >= 0 ? rooms.size() : 0;
  return std::vector<int>(chosen->begin(), chosen->end());
}

SolveOptions route_solve_options() {
  SolveOptions o;
  o.require_terminal = false;
  o.allow_life_loss = false;
  return o;
}

std::vector<CellDimension> parse_cell_dimensions(std::string_view text) {
  std::vector<CellDimension> out;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    std::string_view item = text.substr(begin, end - begin);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    const std::size_t slash = item.find('/');
    CellDimension d;
    d.info_name = std::string(item.substr(0, slash));
    if (slash != std::string_view::npos) {
      const std::string_view digits = item.substr(slash + 1);
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), d.divisor);
      if (ec != std::errc() || ptr != digits.data() + digits.size() || d.divisor < 1) {
        throw_invalid_argument("cell '" + std::string(item) + "': divisor must be an integer >= 1");
      }
    }
    if (d.info_name.empty()) throw_invalid_argument("cell list '" + std::string(text) + "': empty info name");
    out.push_back(std::move(d));
    begin = end + 1;
  }
  return out;
}

CartSolverOptions default_cart_solver_options(const emu::EnvSpec& spec) {
  CartSolverOptions o;
  for (const CellDimension& d :
       std::initializer_list<CellDimension>{{"room", 1}, {"x", 8}, {"y", 8}, {"inventory", 1}, {"score", 1}}) {
    if (emu::info_index(spec, d.info_name) >= 0) o.cell.push_back(d);
  }
  if (emu::info_index(spec, "room") >= 0) o.room_info = "room";
  if (emu::info_index(spec, "lives") >= 0) o.lives_info = "lives";
  return o;
}

}  // namespace xacktr::expert
