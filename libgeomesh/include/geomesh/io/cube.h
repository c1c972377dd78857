#pragma once
/// \file cube.h
/// Regular 3-D grids of cell values, the input of extraction (paper sec. 2: velocity or label
/// cubes): GOCAD Voxets (`.vo` header and its property files) and raw binary cubes described by
/// a JSON sidecar (`CUBE.json`). Each value is the centre of a cuboid cell. A header is read and
/// checked against its files first (sizes, types) so that nothing is allocated for a cube the
/// files cannot hold; values are then streamed in slabs of whole layers, so that a cube larger
/// than memory can be classified on the fly.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

/// How one value is stored (ibm32: IBM System/360 single precision, SEG-Y's format 1; text:
/// whitespace-separated numbers, such as an ASCII matrix, in the file order the header gives).
enum class CubeDtype { uint8, int8, uint16, int16, uint32, int32, float32, float64, ibm32, text };

/// "uint8", "int16", "float32", ... \throws InvalidInput for an unknown name.
CubeDtype parse_cube_dtype(const std::string& name);
const char* to_string(CubeDtype dtype);
/// Bytes per value (0 for text).
int dtype_size(CubeDtype dtype);

/// Where one property's values are and how they are stored.
struct CubeProperty {
    std::string name;
    std::string file;              ///< path of the values (resolved against the header's folder)
    std::uint64_t offset = 0;      ///< bytes before the first value
    std::uint64_t column_gap = 0;  ///< w-fastest files: bytes between two columns (a SEG-Y trace
                                   ///< header)
    CubeDtype dtype = CubeDtype::float32;
    bool big_endian = false;
    std::optional<double> no_data;  ///< values equal to it are no data (as NaN always is)
};

/// A regular grid of cells, without its values.
struct CubeHeader {
    std::string source;                         ///< the header file
    std::string format;                         ///< "voxet", "raw" or "segy"
    std::array<std::int64_t, 3> dims{0, 0, 0};  ///< cells along u, v, w (w is the vertical axis;
                                                ///< a 2-D section has dims[1] == 1)
    Vec3 origin{0.0, 0.0, 0.0};                 ///< centre of cell (0, 0, 0) [model units]
    std::array<Vec3, 3> step{};                 ///< from one cell centre to the next along u, v, w
    bool u_fastest = true;  ///< file order: u fastest (index i + nu*(j + nv*k)), else w fastest
                            ///< in columns: column j + nv*i (v_columns) or i + nu*j
    bool v_columns = true;  ///< w-fastest files: the columns run along v first
    bool z_positive_down = false;  ///< the vertical coordinate is a depth
    std::vector<CubeProperty> properties;

    std::uint64_t cells() const;
    /// Centre of cell (i, j, k).
    Vec3 centre(std::int64_t i, std::int64_t j, std::int64_t k) const;
    /// The property called `name`; the only one when `name` is empty and there is one.
    /// \throws InvalidInput naming the properties there are.
    const CubeProperty& property(const std::string& name) const;
};

/// Options of read_cube_header.
struct CubeHeaderOptions {
    /// SEG-Y: factor from the sample axis (the sample interval in ms for time, or the file's
    /// depth unit) to model units; > 0.
    double z_scale = 1.0;
};

/// Reads and checks a cube header: a SEG-Y file (`.sgy`, `.segy`: a post-stack 3-D cube, one
/// trace per inline and crossline, geometry from the trace headers: inline (byte 189),
/// crossline (193), CDP X/Y (181, 185) with their scalar (71); samples along w, depth-like
/// (z positive down) from the delay (109) by the sample interval), a GOCAD Voxet (`.vo`) or a
/// JSON sidecar (`.json`) with
/// `dims`, `origin` (centre of the first cell), `spacing`, `dtype`, `endian`, `order`
/// (`x-fastest` or `z-fastest`), `z_positive` (`up` or `down`), `no_data` and `properties`
/// (name -> file, relative to the sidecar). Every property file must exist and hold the values
/// the header declares. \throws IoError (unreadable, malformed: names the file and line or key)
/// or InvalidInput (inconsistent: names the file and what disagrees).
CubeHeader read_cube_header(const std::string& path, const CubeHeaderOptions& options = {});

/// What reading the values met.
struct CubeReadStats {
    std::uint64_t values = 0;
    std::uint64_t no_data = 0;    ///< values equal to the property's no-data value
    std::uint64_t nan = 0;        ///< NaN values (no data too)
    double min = 0.0, max = 0.0;  ///< over the values with data (0 when there is none)
};

/// Called with consecutive slabs of whole w-layers [k0, k0 + nk): values[i + nu*(j + nv*(k -
/// k0))], NaN where there is no data.
using CubeSlabFn =
    std::function<void(std::int64_t k0, std::int64_t nk, const std::vector<double>&)>;

/// Streams property `name` of the cube in slabs of `layers` w-layers (the last may be thinner).
/// \throws IoError when a file cannot be read.
CubeReadStats read_cube_slabs(const CubeHeader& header,
                              const std::string& name,
                              std::int64_t layers,
                              const CubeSlabFn& slab);

/// All the values of property `name`, u fastest, NaN where there is no data. \throws
/// InvalidInput, before allocating, when they would take more than `max_bytes`.
std::vector<double> read_cube_values(const CubeHeader& header,
                                     const std::string& name,
                                     CubeReadStats* stats = nullptr,
                                     std::uint64_t max_bytes = std::uint64_t(8) << 30);

}  // namespace geomesh
