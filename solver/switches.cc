#include "solver/switches.h"

#include <cmath>

#include "solver/id_map.h"

namespace hcc::solver {

double trajectory_rate(const ExprPool& pool, ExprId e, const EvalPoint& at, std::size_t num_vars,
                       std::span<const double> rate) {
  const double h = 1e-7 * (1.0 + std::abs(at.t));
  std::vector<double> shifted(at.y, at.y + num_vars);
  for (std::size_t i = 0; i < num_vars && i < rate.size(); ++i) shifted[i] += h * rate[i];
  double later = evaluate(pool, e, EvalPoint{shifted.data(), at.yp, at.params, at.t + h});
  return (later - evaluate(pool, e, at)) / h;
}

namespace {

// A piece the arguments leave at once is replaced by the next one; at a corner of a grid
// cell that is two steps, and no sensible piecewise function needs more.
constexpr int kMaxPieceSteps = 4;
// How far past a boundary the arguments are moved to ask for the next piece (in time,
// relative to 1 + |t|): well beyond rounding, far below any piece's width in time.
constexpr double kPieceNudge = 1e-12;

class Freezer {
 public:
  Freezer(ExprPool& pool, const SwitchPoint& at)
      : pool_(pool), at_(at), rates_(at.rate_of_var.empty() ? at.yp : at.rate_of_var) {}

  ExprId map(ExprId e) {
    auto order = topological_order(pool_, std::span<const ExprId>(&e, 1));
    for (std::int32_t k : order) {
      if (done_.contains(k)) continue;
      done_.emplace(k, rebuild(ExprId{k}).index);
    }
    return ExprId{done_.at(e.index)};
  }

  std::vector<ExprId> switches;
  std::vector<int> sides;

 private:
  double value(ExprId e) const {
    return evaluate(pool_, e, EvalPoint{at_.y.data(), at_.yp.data(), at_.params.data(), at_.t});
  }
  double rate(ExprId e) const {
    return trajectory_rate(pool_, e,
                           EvalPoint{at_.y.data(), at_.yp.data(), at_.params.data(), at_.t},
                           at_.y.size(), rates_);
  }
  static double sign_of(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }
  // Whether g (value v, rate r) is on its boundary by the caller's rule.
  bool near(ExprId g, double v, double r) const {
    if (v == 0.0) return true;
    if (!at_.on_boundary) return false;
    const Node& n = pool_.node(g);
    if (n.op == Op::kSub) return at_.on_boundary(value(ExprId{n.a}), value(ExprId{n.b}), r, at_.t);
    return at_.on_boundary(v, 0.0, r, at_.t);
  }
  // The sign g has just after now: its value's, or on its boundary its rate's (then the
  // value's if it is at rest, 0 if both are 0).
  double side(ExprId g) const {
    double v = value(g);
    double r = rate(g);
    if (!near(g, v, r)) return sign_of(v);
    return r != 0.0 ? sign_of(r) : sign_of(v);
  }
  // Records the switching function g (mapped), on whose `s` side the branch holds.
  ExprId sw(ExprId g, double s) {
    if (!pool_.constant_value(g)) {
      switches.push_back(g);
      sides.push_back(static_cast<int>(s));
    }
    return g;
  }
  ExprId mapped(std::int32_t k) const { return ExprId{done_.at(k)}; }

  ExprId rebuild(ExprId id) {
    const Node n = pool_.node(id);  // a copy: building nodes below may move the pool's array
    const ExprId a = n.a >= 0 && op_arity(n.op) >= 1 ? ExprId{n.a} : ExprId{};
    const ExprId b = n.b >= 0 && op_arity(n.op) >= 2 ? ExprId{n.b} : ExprId{};
    const ExprId c = n.c >= 0 && op_arity(n.op) >= 3 ? ExprId{n.c} : ExprId{};
    switch (n.op) {
      case Op::kConst:
      case Op::kVar:
      case Op::kDer:
      case Op::kParam:
      case Op::kTime:
        return id;
      case Op::kAbs: {
        ExprId u = mapped(a.index);
        double s = side(a);
        sw(u, s);
        return s < 0 ? pool_.neg(u) : u;
      }
      case Op::kSign: {
        double s = side(a);
        sw(mapped(a.index), s);
        return pool_.constant(s);
      }
      case Op::kFloor:
      case Op::kCeil: {
        ExprId u = mapped(a.index);
        double v = value(a);
        double r = rate(a);
        double k = n.op == Op::kFloor ? std::floor(v) : std::ceil(v);
        const double step = std::nearbyint(v);
        if (v == step || (at_.on_boundary && at_.on_boundary(v, step, r, at_.t))) {
          // On a step (or a rounding error from it): the one it is moving into.
          k = step;
          if (n.op == Op::kFloor && r < 0) k -= 1.0;
          if (n.op == Op::kCeil && r > 0) k += 1.0;
        }
        // floor stays k while k <= u < k + 1; ceil stays k while k - 1 < u <= k.
        double lo = n.op == Op::kFloor ? k : k - 1.0;
        sw(pool_.sub(u, pool_.constant(lo)), 1.0);
        sw(pool_.sub(u, pool_.constant(lo + 1.0)), -1.0);
        return pool_.constant(k);
      }
      case Op::kMin:
      case Op::kMax: {
        ExprId ua = mapped(a.index), ub = mapped(b.index);
        ExprId g = pool_.sub(ExprId{a}, ExprId{b});
        double s = side(g);  // a - b
        sw(pool_.sub(ua, ub), s);
        bool first = n.op == Op::kMin ? s <= 0 : s >= 0;
        return first ? ua : ub;
      }
      case Op::kLt:
      case Op::kLe:
      case Op::kGt:
      case Op::kGe:
      case Op::kEq:
      case Op::kNe: {
        ExprId ua = mapped(a.index), ub = mapped(b.index);
        double d = side(pool_.sub(a, b));  // the sign of a - b (on its boundary: its rate's)
        // An equality holds only at an instant (a crossing), never over an interval.
        bool truth = false;
        switch (n.op) {
          case Op::kLt:
            truth = d < 0;
            break;
          case Op::kLe:
            truth = d <= 0;
            break;
          case Op::kGt:
            truth = d > 0;
            break;
          case Op::kGe:
            truth = d >= 0;
            break;
          case Op::kEq:
            truth = d == 0;
            break;
          default:
            truth = d != 0;
        }
        sw(pool_.sub(ua, ub), d);
        return truth ? pool_.one() : pool_.zero();
      }
      case Op::kSelect: {  // node layout: a = if true, b = if false, c = the condition
        ExprId cond = mapped(c.index);
        auto cv = pool_.constant_value(cond);
        if (!cv) {
          // A real-valued condition: its branch holds while it keeps its sign (c != 0).
          cv = value(c);
          sw(cond, sign_of(*cv));
        }
        return *cv != 0.0 ? mapped(a.index) : mapped(b.index);
      }
      case Op::kPowInt:
        return pool_.powi(mapped(a.index), n.aux);
      case Op::kPow:
        return pool_.pow(mapped(a.index), mapped(b.index));
      case Op::kCall:
      case Op::kCallGrad: {
        std::vector<ExprId> args;
        for (std::int32_t k : pool_.call_args(id)) args.push_back(mapped(k));
        int fid = n.aux;
        if (auto pieces = pool_.function(fid).pieces) {
          // A piecewise native: the piece that holds now (or that the arguments move
          // into), whose boundaries are switching functions of the arguments.
          std::vector<double> at, rates;
          for (std::int32_t k : pool_.call_args(id)) {
            at.push_back(value(ExprId{k}));
            rates.push_back(rate(ExprId{k}));
          }
          std::int64_t piece = pieces->piece_at(at.data(), rates.data());
          // A piece the arguments are leaving at once (on one of its boundaries by the
          // caller's rule, a rounding error inside, moving out) is not the one that holds:
          // ask again just past that boundary (a corner may take two steps).
          for (int step = 0; step < kMaxPieceSteps && at_.on_boundary; ++step) {
            bool leaving = false;
            for (const AffineBoundary& bnd : pieces->boundaries(piece)) {
              double gv = bnd.offset, gr = 0.0;
              for (std::size_t k = 0; k < at.size() && k < bnd.coef.size(); ++k) {
                gv += bnd.coef[k] * at[k];
                gr += bnd.coef[k] * rates[k];
              }
              if (gv < 0.0 || gr >= 0.0 || !at_.on_boundary(gv, 0.0, gr, at_.t)) continue;
              const double dt = 2.0 * gv / -gr + kPieceNudge * (1.0 + std::abs(at_.t));
              for (std::size_t k = 0; k < at.size(); ++k) at[k] += rates[k] * dt;
              leaving = true;
              break;
            }
            if (!leaving) break;
            piece = pieces->piece_at(at.data(), rates.data());
          }
          for (const AffineBoundary& bnd : pieces->boundaries(piece)) {
            ExprId g = pool_.constant(bnd.offset);
            for (std::size_t k = 0; k < args.size() && k < bnd.coef.size(); ++k) {
              if (bnd.coef[k] != 0.0)
                g = pool_.add(g, pool_.mul(pool_.constant(bnd.coef[k]), args[k]));
            }
            sw(g, 1.0);
          }
          fid = pool_.piece_function(fid, piece);
        }
        return n.op == Op::kCall ? pool_.call(fid, args) : pool_.call_gradient(fid, n.c, args);
      }
      default:
        break;
    }
    if (op_arity(n.op) == 1) return pool_.unary(n.op, mapped(a.index));
    return pool_.binary(n.op, mapped(a.index), mapped(b.index));
  }

  ExprPool& pool_;
  const SwitchPoint& at_;
  std::span<const double> rates_;  // how each variable slot moves (rate_of_var, else yp)
  IdMap done_;                     // node -> its rebuilt node
};

}  // namespace

FrozenExprs freeze_switches(ExprPool& pool, std::span<const ExprId> exprs, const SwitchPoint& at) {
  Freezer f(pool, at);
  FrozenExprs out;
  for (ExprId e : exprs) out.exprs.push_back(f.map(e));
  for (std::size_t k = 0; k < f.switches.size(); ++k) {  // each once (hash-consed ids)
    bool seen = false;
    for (ExprId h : out.switches) seen = seen || h == f.switches[k];
    if (seen) continue;
    out.switches.push_back(f.switches[k]);
    out.sides.push_back(f.sides[k]);
  }
  return out;
}

}  // namespace hcc::solver
