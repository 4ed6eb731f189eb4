#pragma once
// The board experiment with the laser's echoes (issue 16 §3): the fusion pipeline run once more
// on the same sweep, now carrying the echo counts the simulated UTM-30LX gave (multi-echo,
// CaptureConfig::laser_echoes), so that a beam with a second echo is flagged mixed
// (rc::fusion::EchoMixedRule of FusionConfig) instead of being judged from its neighbours only.
// The plain run (no echo information) is the experiment's own.
#include <rc/fusion/fusion.hpp>
#include <rc/io/json.hpp>
#include <rc/sensors/laser_types.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rc::experiments {

// What the pipeline gives on one sweep: board points scored, excluded, correct (board.cpp's Score).
struct BoardRun {
  int board_points = 0, excluded = 0, correct = 0;
  int mixed_by_echo = 0;  // points flagged from a second echo
};

struct EchoComparison {
  BoardRun plain, echoes;
  int beams_two_echoes = 0;  // beams of the sweep with a second echo
  int lines_with_echoes = 0;
};

// sweep: the experiment's sweep (lines of `lines` stamped in [t0_us, t1_us), in order, after any
// range smoothing); plain: the experiment's own result on it. run(sweep) runs the same pipeline
// on a sweep and scores it. Throws std::runtime_error if the lines carry no echoes.
EchoComparison compareEchoes(const rc::fusion::SweepData& sweep, const std::vector<rc::sensors::Line>& lines,
                             std::int64_t t0_us, std::int64_t t1_us, const BoardRun& plain,
                             const std::function<BoardRun(const rc::fusion::SweepData&)>& run);

// The comparison's JSON keys set on j: fraction_correct_echoes / _no_echoes, excluded_echoes /
// _no_echoes, wrong_echoes / _no_echoes, mixed_by_echo, beams_two_echoes, echo_mixed_rule.
void setEchoKeys(rc::io::Json& j, const EchoComparison& c, rc::fusion::EchoMixedRule rule);

}  // namespace rc::experiments
