// vdb_photon — process memory: figures for the summary, and the memory budget of a run.
//
// The budget is `--max-memory` when given, else the machine's memory (physical memory, or the
// cgroup's limit when that is lower). The front end checks its estimates of the big buffers
// (image, photon map) against it before allocating them and reserves what the image will need;
// the photon tracer stops a pass whose map outgrows what is left (see docs/robustness.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace vdbp {

/// Peak resident set size of this process in bytes (VmHWM), 0 if unknown.
uint64_t peakMemoryBytes();
/// Current resident set size of this process in bytes (VmRSS), 0 if unknown.
uint64_t residentMemoryBytes();
/// The machine's memory: physical memory, or the cgroup (v2 memory.max, v1
/// memory.limit_in_bytes) limit when that is lower; 0 if unknown.
uint64_t machineMemoryBytes();
/// "512 B", "12.3 KiB", "123.4 MiB", "1.23 GiB"
std::string formatBytes(uint64_t bytes);

/// Parses a size: a number (decimals allowed) with an optional binary suffix K, M, G or T
/// (also KB/KiB, ..., case-insensitive; powers of 1024), or plain bytes: "8G", "512M", "1.5g",
/// "1000000". Returns nullopt for anything else, for 0, and for sizes over 2^62 bytes.
std::optional<uint64_t> parseByteSize(const std::string &text);

/// Sets the run's memory limit in bytes (`--max-memory`); 0 = the machine's memory. Also clears
/// the reservation. Thread-safe; set it before the work starts.
void setMemoryLimit(uint64_t bytes);
/// The limit in force: the one set, else machineMemoryBytes() (else unlimited, UINT64_MAX).
uint64_t memoryLimitBytes();
/// Whether the limit is the user's (`--max-memory`) rather than the machine's.
bool memoryLimitIsUsers();
/// "--max-memory 8.00 GiB" or "the machine's memory (23.54 GiB)", for messages.
std::string memoryLimitText();

/// Memory promised to a later stage (the image buffers, allocated after the photon pass), which
/// earlier stages must leave free. Replaces the previous reservation.
void reserveMemory(uint64_t bytes);
uint64_t reservedMemoryBytes();
/// What is left for a stage that is about to allocate: limit − resident − reserved (0 if none).
uint64_t availableMemoryBytes();

/// What the program is doing, for the message of an allocation failure caught at the top
/// (main's std::bad_alloc): "loading the scene", "the photon pass", ... A string literal (it is
/// kept, not copied); set by the front end between its steps, from one thread; "" = unknown.
void setMemoryStage(const char *stage);
/// "vdb_photon: error: out of memory during the photon pass: the system refused an allocation
/// (resident 51.9 MiB, peak 236.0 MiB, budget the machine's memory (23.54 GiB)); lower --photons
/// or the resolution, or free memory on the machine", for a std::bad_alloc nothing below caught
/// (the budget checks passed: the machine or a ulimit ran out first). Falls back to
/// "vdb_photon: error: out of memory" when building the message fails.
std::string outOfMemoryMessage() noexcept;

}  // namespace vdbp
