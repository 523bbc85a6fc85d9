#include "xacktr/emu/wrapper.h"

#include "xacktr/core/error.h"
#include "xacktr/emu/snapshot.h"

namespace xacktr::emu {

EnvWrapper::EnvWrapper(std::unique_ptr<Env> inner, const std::string& tag) : inner_(std::move(inner)) {
  if (!inner_) throw_invalid_argument("wrapper '" + tag + "' needs an inner env");
  spec_ = inner_->spec();
  snapshot_name_ = spec_.name + "|" + tag;
}

void EnvWrapper::snapshot_into(std::vector<std::uint8_t>& out) const {
  SnapshotWriter snap(out, snapshot_name_, state_version(), content_hash());
  save_state(snap.writer());
  const std::size_t length_at = out.size();
  snap.writer().put(std::uint32_t{0});
  inner_->snapshot_into(out);
  const auto inner_size = static_cast<std::uint32_t>(out.size() - length_at - sizeof(std::uint32_t));
  std::memcpy(out.data() + length_at, &inner_size, sizeof inner_size);
  snap.finish();
}

void EnvWrapper::restore(std::span<const std::uint8_t> snapshot) {
  ByteReader reader = open_snapshot(snapshot, snapshot_name_, state_version(), content_hash());
  std::function<void()> commit = load_state(reader);
  const auto inner_size = reader.get<std::uint32_t>();
  const auto inner_blob = reader.get_bytes(inner_size, "inner snapshot");
  reader.expect_end();
  inner_->restore(inner_blob);  // throws, leaving the inner env unchanged, on damage
  commit();
}

Env& innermost(Env& env) noexcept {
  Env* e = &env;
  while (auto* w = dynamic_cast<EnvWrapper*>(e)) e = &w->inner();
  return *e;
}

const Env& innermost(const Env& env) noexcept {
  const Env* e = &env;
  while (const auto* w = dynamic_cast<const EnvWrapper*>(e)) e = &w->inner();
  return *e;
}

}  // namespace xacktr::emu
