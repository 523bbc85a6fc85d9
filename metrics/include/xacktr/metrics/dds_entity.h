// A small RAII layer over the Cyclone DDS C API (dds/dds.h): owning handles for participant,
// topic, writer, reader, read condition and waitset, and a QoS builder. Serialization is never
// written by hand: topics are created from idlc-generated descriptors and the typed Writer/Reader
// pass the generated C structs straight to dds_write / dds_take.
//
// Failures throw xacktr::Error(kIo) naming the DDS call and Cyclone's return code text.
// Threading: Cyclone's entity operations are thread-safe; these wrappers add no shared state, but
// one wrapper object must not be moved or destroyed while another thread uses it.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <span>
#include <utility>

namespace xacktr::metrics::dds {

[[noreturn]] void throw_dds_error(const char* operation, dds_return_t code);

// Returns `result` when it is a valid handle / success code, else throws naming `operation`.
inline dds_entity_t check(dds_entity_t result, const char* operation) {
  if (result < 0) throw_dds_error(operation, result);
  return result;
}

[[nodiscard]] inline dds_duration_t to_duration(std::chrono::nanoseconds d) noexcept {
  return d.count() < 0 ? 0 : static_cast<dds_duration_t>(d.count());
}

// Owns one entity handle; dds_delete on destruction (which also deletes the entity's children:
// declare children after their parent so that they are destroyed first).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~Entity() { reset(); }

  [[nodiscard]] dds_entity_t handle() const noexcept { return handle_; }
  [[nodiscard]] bool valid() const noexcept { return handle_ > 0; }
  void reset() noexcept {
    if (handle_ > 0) (void)dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

// Owning dds_qos_t with chainable setters.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
  Qos& operator=(Qos&&) = delete;
  ~Qos() {
    if (qos_ != nullptr) dds_delete_qos(qos_);
  }

  Qos& best_effort() {
    dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& reliable(std::chrono::nanoseconds max_blocking) {
    dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, to_duration(max_blocking));
    return *this;
  }
  Qos& keep_last(std::int32_t depth) {
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& volatile_durability() {
    dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
    return *this;
  }
  Qos& transient_local() {
    dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }
  // How many samples per instance a transient-local writer keeps for late-joining readers
  // (Cyclone takes this from the durability-service history, default keep-last 1).
  Qos& late_joiner_history(std::int32_t depth) {
    dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
    return *this;
  }
  [[nodiscard]] const dds_qos_t* get() const noexcept { return qos_; }

 private:
  dds_qos_t* qos_;
};

// The configuration used when CYCLONEDDS_URI is unset or empty: loopback only, no multicast
// (the text of metrics/config/cyclonedds-loopback.xml, checked by a test). Metrics reach a network
// only when the user names a configuration in CYCLONEDDS_URI (docs/metrics.md, "Security").
[[nodiscard]] const char* loopback_config();
// Sets CYCLONEDDS_URI to loopback_config() when it is unset or empty; once per process, before
// the first domain is created (Participant calls it). Returns whether the default was applied.
bool apply_default_config();

class Participant : public Entity {
 public:
  // Creates the domain on first use in this process: Cyclone then reads its configuration from
  // CYCLONEDDS_URI, the loopback one unless the user set another (an invalid configuration makes
  // this throw).
  explicit Participant(dds_domainid_t domain)
      : Entity(check((apply_default_config(), dds_create_participant(domain, nullptr, nullptr)),
                     "dds_create_participant")) {}
};

class Topic : public Entity {
 public:
  Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor, const char* name, const Qos& qos)
      : Entity(
            check(dds_create_topic(participant.handle(), &descriptor, name, qos.get(), nullptr), "dds_create_topic")) {}
};

// T is the idlc-generated C struct of `topic`'s descriptor.
template <class T>
class Writer : public Entity {
 public:
  Writer(const Participant& participant, const Topic& topic, const Qos& qos)
      : Entity(
            check(dds_create_writer(participant.handle(), topic.handle(), qos.get(), nullptr), "dds_create_writer")) {}

  // DDS_RETCODE_OK or Cyclone's error (DDS_RETCODE_TIMEOUT when a reliable write could not get
  // history space within max_blocking).
  dds_return_t write(const T& sample) const noexcept { return dds_write(handle(), &sample); }

  // Number of readers currently matched (discovered, compatible QoS).
  [[nodiscard]] std::uint32_t matched_readers() const {
    dds_publication_matched_status_t status{};
    check(dds_get_publication_matched_status(handle(), &status), "dds_get_publication_matched_status");
    return status.current_count;
  }
};

template <class T>
class Reader : public Entity {
 public:
  Reader(const Participant& participant, const Topic& topic, const Qos& qos)
      : Entity(
            check(dds_create_reader(participant.handle(), topic.handle(), qos.get(), nullptr), "dds_create_reader")) {}

  // Takes up to kBatch samples (loaned from Cyclone, returned before this returns) and calls
  // on_sample(const T&, const dds_sample_info_t&) for each one that carries data. Returns the
  // number of samples taken (including those without valid data).
  template <class F>
  int take(F&& on_sample) const {
    constexpr int kBatch = 64;
    void* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(handle(), samples, infos, kBatch, kBatch);
    if (n < 0) throw_dds_error("dds_take", n);
    struct LoanGuard {
      dds_entity_t reader;
      void** samples;
      dds_return_t n;
      ~LoanGuard() { (void)dds_return_loan(reader, samples, n); }
    } guard{handle(), samples, n};
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) on_sample(*static_cast<const T*>(samples[i]), infos[i]);
    }
    return n;
  }

  // Number of writers currently matched.
  [[nodiscard]] std::uint32_t matched_writers() const {
    dds_subscription_matched_status_t status{};
    check(dds_get_subscription_matched_status(handle(), &status), "dds_get_subscription_matched_status");
    return status.current_count;
  }
};

// Triggers while its reader has samples in the given states (e.g. DDS_ANY_STATE).
class ReadCondition : public Entity {
 public:
  ReadCondition(const Entity& reader, std::uint32_t mask)
      : Entity(check(dds_create_readcondition(reader.handle(), mask), "dds_create_readcondition")) {}
};

class WaitSet : public Entity {
 public:
  explicit WaitSet(const Participant& participant)
      : Entity(check(dds_create_waitset(participant.handle()), "dds_create_waitset")) {}

  void attach(const Entity& condition, dds_attach_t token) const {
    check(dds_waitset_attach(handle(), condition.handle(), token), "dds_waitset_attach");
  }
  void detach(const Entity& condition) const {
    check(dds_waitset_detach(handle(), condition.handle()), "dds_waitset_detach");
  }

  // Blocks until an attached condition triggers or `timeout` passes; writes the tokens of the
  // triggered conditions into `triggered` and returns how many triggered (0 on timeout).
  std::size_t wait(std::chrono::nanoseconds timeout, std::span<dds_attach_t> triggered) const {
    const dds_return_t n = dds_waitset_wait(handle(), triggered.data(), triggered.size(), to_duration(timeout));
    if (n < 0) throw_dds_error("dds_waitset_wait", n);
    return static_cast<std::size_t>(n);
  }
};

}  // namespace xacktr::metrics::dds
