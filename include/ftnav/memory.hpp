// What a run may allocate, and what a scenario of a given size will need: checked before the
// agents are made, so that a scenario too large for the machine is refused with one line
// naming its field (exit 2) instead of aborting on an allocation halfway (docs/reliability.md).
#pragma once

#include <cstddef>

namespace ftnav {

/// Bytes this process may still allocate: the smaller of the machine's available memory
/// (/proc/meminfo MemAvailable) and the address-space limit (ulimit -v, `--max-memory`) less
/// the address space in use. SIZE_MAX where neither is known.
std::size_t memory_available();

/// Bytes a run of n kinetic and m static agents in `dimension` holds at its peak, about: the
/// scenario's arrays, the state, the step's grids and scratch, a controller's memory (190-250
/// B per kinetic agent in 2D for lbf: docs/performance.md) and the JSON documents of
/// scenario.json and summary.json: 1000 B per kinetic agent in 2D, 1300 in 3D, 300 per static.
std::size_t run_memory_estimate(std::size_t n, std::size_t m, int dimension);

/// The address space this process maps now [bytes] (/proc/self/status VmSize; 0 if unknown):
/// its code, libraries and heap, which an address-space limit counts too.
std::size_t address_space_in_use();

/// Sets the address-space limit of this process (`--max-memory`) [bytes]; later allocations
/// beyond it fail (std::bad_alloc: exit 1) and memory_available() sees it.
void set_memory_limit(std::size_t bytes);

}  // namespace ftnav
