#pragma once

// What an acknowledged store write survives: the one choice of the store
// that the daemon's command line exposes (--durability), in its own header
// so that the options need not include the store.

namespace drc::store {

/// See the durability contract in store.h.
enum class Durability {
  kPower,    ///< synchronous=FULL: an fsync per commit; survives power loss
  kProcess,  ///< synchronous=NORMAL: survives kill -9 of any process, not power loss
};

}  // namespace drc::store
