#include "env_cli.h"

#include <opencv2/imgproc.hpp>

#include "xacktr/core/error.h"
#include "xacktr/core/file_io.h"
#include "xacktr/emu/action_list.h"
#include "xacktr/emu/registry.h"

namespace xacktr::cli {

void add_env_args(CLI::App& cmd, EnvArgs& args) {
  cmd.add_option("env", args.name, "Environment name, e.g. maze:my-way-home or cart:PATH (see `xacktr envs`)")
      ->required();
  cmd.add_option("-o,--option", args.options, "Env option key=value (repeatable), e.g. width=320");
  cmd.add_flag("--preprocess", args.preprocess,
               "Apply the standard preprocessing (frame skip 4, max-pool, gray, HUD mask, 84x84, stack 4)");
}

std::unique_ptr<emu::Env> make_env_from_args(const EnvArgs& args) {
  emu::EnvOptions options;
  for (const auto& kv : args.options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) throw_invalid_argument("--option needs key=value, got '" + kv + "'");
    options[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  auto env = emu::make_env(args.name, options);
  if (args.preprocess) env = emu::make_preprocessed(std::move(env), emu::PreprocessConfig{});
  return env;
}

cv::Mat frame_to_bgr(const emu::FrameView& frame, int scale) {
  const auto& s = frame.spec;
  cv::Mat out;
  if (s.layout == emu::PixelLayout::kPlanar) {
    cv::Mat strip(s.height, s.width * s.channels, CV_8UC1);
    for (int c = 0; c < s.channels; ++c) {
      const cv::Mat plane(s.height, s.width, CV_8UC1,
                          const_cast<std::uint8_t*>(frame.data) + static_cast<std::size_t>(c) * s.width * s.height);
      plane.copyTo(strip(cv::Rect(c * s.width, 0, s.width, s.height)));
    }
    cv::cvtColor(strip, out, cv::COLOR_GRAY2BGR);
  } else if (s.channels == 3) {
    const cv::Mat rgb(s.height, s.width, CV_8UC3, const_cast<std::uint8_t*>(frame.data));
    cv::cvtColor(rgb, out, cv::COLOR_RGB2BGR);
  } else if (s.channels == 1) {
    const cv::Mat gray(s.height, s.width, CV_8UC1, const_cast<std::uint8_t*>(frame.data));
    cv::cvtColor(gray, out, cv::COLOR_GRAY2BGR);
  } else {
    throw_invalid_argument("cannot draw an interleaved frame with " + std::to_string(s.channels) + " channels");
  }
  if (scale > 1) cv::resize(out, out, cv::Size(), scale, scale, cv::INTER_NEAREST);
  return out;
}

std::vector<int> read_actions_file(const std::string& path, const emu::EnvSpec& spec) {
  return emu::parse_action_list(read_text_file(path), path, spec);
}

}  // namespace xacktr::cli
