#include "xacktr/metrics/dds_entity.h"

#include <cstdlib>
#include <mutex>
#include <string>

#include "xacktr/core/error.h"

namespace xacktr::metrics::dds {

void throw_dds_error(const char* operation, dds_return_t code) {
  throw Error(ErrorKind::kIo, std::string("DDS: ") + operation + " failed: " + dds_strretcode(code) + " (" +
                                  std::to_string(code) + ")");
}

const char* loopback_config() {
  return R"(<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>)";
}

bool apply_default_config() {
  static std::once_flag once;
  static bool applied = false;
  std::call_once(once, [] {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (uri == nullptr || *uri == '\0') applied = ::setenv("CYCLONEDDS_URI", loopback_config(), 1) == 0;
  });
  return applied;
}

}  // namespace xacktr::metrics::dds

#if defined(__SANITIZE_THREAD__)
// ThreadSanitizer builds (-DXACKTR_SANITIZER=thread): libddsc is not instrumented, so TSan sees
// the memory accesses of the interceptors Cyclone calls (recvmsg/sendmsg into its receive and
// send buffers, memcpy, free, pthread_mutex_destroy) but not the ddsrt atomics that order them,
// and reports races whose both sides are inside libddsc. This ignores exactly those: accesses
// made by interceptors called from libddsc. Accesses by xacktr code stay checked. Compiled into
// this file because every DDS user links it (the wrappers throw through throw_dds_error), so every
// executable that uses xacktr::metrics gets it without TSAN_OPTIONS (the tsan preset's options
// stay as they are). docs/metrics.md ("ThreadSanitizer") lists the reports this covers.
extern "C" const char* __tsan_default_suppressions() { return "called_from_lib:libddsc.so\n"; }
#endif
