// vdb_photon — how many CPUs this process may use (`--threads 0`, docs/farm.md).
//
// A farm scheduler gives a job some CPUs in two ways: an affinity mask or cpuset (Slurm's
// task/affinity and task/cgroup, taskset, OpenCue's cores) and a CPU quota (cgroup v2
// `cpu.max`, v1 `cpu.cfs_quota_us` / `cpu.cfs_period_us`, as Docker's --cpus and Kubernetes
// limits set). The process may use the smaller of the two, quotas rounded up.
#pragma once

#include <string>

namespace vdbp {

/// @brief What availableCpus() found, for the -v log.
struct CpuBudget {
    int affinity = 0;  ///< CPUs in the affinity mask (sched_getaffinity), or hardware threads
    int quota = 0;     ///< CPUs the cgroup quota allows (rounded up), 0 = no quota
    int cpus() const { return quota > 0 && quota < affinity ? quota : affinity; }
    std::string describe() const;
};

CpuBudget cpuBudget();
/// cpuBudget().cpus(): at least 1.
int availableCpus();

/// CPUs a cgroup v2 `cpu.max` line allows ("150000 100000" → 2, "max 100000" → 0 = no limit;
/// anything unreadable → 0).
int cpusFromCgroupMax(const std::string &text);
/// The same for cgroup v1's quota and period (quota −1 → 0).
int cpusFromCfsQuota(long long quotaUs, long long periodUs);

}  // namespace vdbp
