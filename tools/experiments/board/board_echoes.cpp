#include "board_echoes.hpp"

#include <rc/simulation/laser.hpp>

#include <stdexcept>

namespace rc::experiments {

static_assert(rc::sim::LaserModel::kMaxEchoes == rc::sensors::kMaxEchoes, "one echo layout");

EchoComparison compareEchoes(const rc::fusion::SweepData& sweep, const std::vector<rc::sensors::Line>& lines,
                             std::int64_t t0_us, std::int64_t t1_us, const BoardRun& plain,
                             const std::function<BoardRun(const rc::fusion::SweepData&)>& run) {
  EchoComparison out;
  out.plain = plain;
  rc::fusion::SweepData with = sweep;
  with.echo_counts.clear();
  with.echo_counts.reserve(size_t(sweep.lines) * size_t(sweep.beams));
  for (const auto& L : lines) {
    if (L.stamp_us < t0_us || L.stamp_us >= t1_us) continue;
    if (L.echo_counts.size() != size_t(sweep.beams))
      throw std::runtime_error("board: line " + std::to_string(L.seq) + " carries no echoes (capture with laser_echoes)");
    with.echo_counts.insert(with.echo_counts.end(), L.echo_counts.begin(), L.echo_counts.end());
    ++out.lines_with_echoes;
  }
  if (out.lines_with_echoes != sweep.lines)
    throw std::runtime_error("board: " + std::to_string(out.lines_with_echoes) + " lines with echoes for a sweep of " +
                             std::to_string(sweep.lines));
  for (uint8_t c : with.echo_counts) out.beams_two_echoes += c >= 2;
  out.echoes = run(with);
  return out;
}

void setEchoKeys(rc::io::Json& j, const EchoComparison& c, rc::fusion::EchoMixedRule rule) {
  auto frac = [](const BoardRun& r) {
    return r.board_points - r.excluded > 0 ? double(r.correct) / (r.board_points - r.excluded) : 0.0;
  };
  j.set("fraction_correct_echoes", frac(c.echoes))
      .set("fraction_correct_no_echoes", frac(c.plain))
      .set("excluded_echoes", c.echoes.excluded)
      .set("excluded_no_echoes", c.plain.excluded)
      .set("wrong_echoes", c.echoes.board_points - c.echoes.excluded - c.echoes.correct)
      .set("wrong_no_echoes", c.plain.board_points - c.plain.excluded - c.plain.correct)
      .set("mixed_by_echo", c.echoes.mixed_by_echo)
      .set("beams_two_echoes", c.beams_two_echoes)
      .set("echo_mixed_rule", rule == rc::fusion::EchoMixedRule::Add       ? "add"
                              : rule == rc::fusion::EchoMixedRule::Replace ? "replace"
                                                                           : "off");
}

}  // namespace rc::experiments
