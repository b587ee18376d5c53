#include "cli/commands.h"

#include "core/version_config.h"

#include <CLI/Version.hpp>
#include <OpenColorIO/OpenColorIO.h>
#include <OpenEXR/OpenEXRConfig.h>
#include <embree3/rtcore.h>
#include <flann/config.h>
#include <nlohmann/json.hpp>
#include <openvdb/version.h>
#include <png.h>
#include <tbb/version.h>

#include <sstream>

namespace vdbp {

std::string versionText() {
    std::ostringstream os;
    os << "vdb_photon " << VDB_PHOTON_VERSION << "\n";
    os << "  OpenVDB       " << OPENVDB_LIBRARY_VERSION_STRING << "\n";
    RTCDevice dev = rtcNewDevice("threads=1");
    if (dev) {
        const long v = long(rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_VERSION));
        os << "  Embree        " << v / 10000 << '.' << (v / 100) % 100 << '.' << v % 100 << "\n";
        rtcReleaseDevice(dev);
    }
    os << "  OpenEXR       " << OPENEXR_VERSION_STRING << "\n";
    os << "  OpenColorIO   " << OCIO_NAMESPACE::GetVersion() << "\n";
    os << "  oneTBB        " << TBB_runtime_version() << " (built with " << TBB_VERSION_STRING << ")\n";
    os << "  FLANN         " << FLANN_VERSION_ << "\n";
    os << "  nlohmann_json " << NLOHMANN_JSON_VERSION_MAJOR << '.' << NLOHMANN_JSON_VERSION_MINOR << '.'
       << NLOHMANN_JSON_VERSION_PATCH << "\n";
    os << "  CLI11         " << CLI11_VERSION << "\n";
    os << "  libpng        " << png_get_libpng_ver(nullptr) << "\n";
    return os.str();
}

}  // namespace vdbp
