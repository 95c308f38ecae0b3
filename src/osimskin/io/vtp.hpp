// VTK XML PolyData (.vtp) reader: the bone meshes of OpenSim models.
//
// Format reference: "VTK File Formats", section "XML File Formats" (VTK User's Guide, 11th
// ed., and https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html), and the
// behaviour of vtkXMLDataParser for the binary layouts:
//   <VTKFile type="PolyData" byte_order="LittleEndian|BigEndian" header_type="UInt32|UInt64"
//            compressor="vtkZLibDataCompressor">
//     <PolyData><Piece NumberOfPoints=.. NumberOfPolys=.. NumberOfStrips=..>
//       <PointData Normals="name"> <DataArray .../> </PointData>
//       <Points> <DataArray NumberOfComponents="3" .../> </Points>
//       <Polys>  <DataArray Name="connectivity"/> <DataArray Name="offsets"/> </Polys>
//       <Strips> (same) </Strips>    <Verts>, <Lines>: ignored
//     </Piece></PolyData>
//     <AppendedData encoding="raw|base64"> _<bytes> </AppendedData>
//   </VTKFile>
// DataArray format="ascii" (numbers as text), "binary" (base64 inline) or "appended"
// (offset= into AppendedData: bytes for raw, base64 characters for base64). Binary data is
// preceded by a header of header_type integers: uncompressed, one integer (byte count);
// compressed, [nblocks, blocksize, lastblocksize, compressedsize x nblocks] and then the zlib
// streams (lastblocksize 0 means the last block is full). Types Int8..Int64, UInt8..UInt64,
// Float32, Float64.
//
// Output (see mesh.hpp): vertices V x 3 (the file's units; OpenSim: metres), triangles F x 3
// (polygons fan-triangulated (0,i,i+1), strips split with alternating winding as VTK does,
// polygons of fewer than 3 points dropped), normals V x 3 from PointData (the array the
// Normals attribute names, else one named "Normals") or 0 x 3. Several Pieces are concatenated.
// Float32 values are returned exactly as the float the file holds, ASCII ones included.
//
// Everything read from the file is checked against the buffer: a malformed file is an
// InputError naming the file and the element, never a crash; allocations are bounded by what
// the input can hold: a zlib block cannot inflate more than about 1032:1, and all arrays
// together may not decode to more than 1032 times the file's size (arrays pointing at the same
// appended bytes cannot multiply a small file into gigabytes).
#pragma once

#include <filesystem>
#include <string_view>

#include "osimskin/io/mesh.hpp"

namespace osimskin::io {

TriangleMesh read_vtp(const std::filesystem::path& file);

// Parses a .vtp held in memory; `name` names it in errors.
TriangleMesh parse_vtp(std::string_view bytes, const std::filesystem::path& name);

}  // namespace osimskin::io
