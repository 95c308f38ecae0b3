// Tests for the VTK XML PolyData reader.
//
// The shared OpenSim geometry uses only format="ascii" (Float32 points, Int32 or Int64
// connectivity, a few files with header_type="UInt32" and a compressor= attribute that no
// array uses). Every other layout is tested two ways: (1) small files written by VTK 9.1's
// vtkXMLPolyDataWriter, embedded below with the triangles vtkTriangleFilter produced from
// them, and (2) femur_r.vtp re-encoded here in each layout (binary, appended raw/base64,
// zlib in one or many blocks, UInt32/UInt64 headers, both byte orders, every scalar type)
// and compared with the ASCII original.
#include "osimskin/io/vtp.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "osimskin/core/error.hpp"
#include "osimskin/io/mesh.hpp"
#include "support/fuzz_corpus.hpp"
#include "support/input_error.hpp"
#include "support/test_data.hpp"

namespace osimskin::io {
namespace {

namespace fs = std::filesystem;

using test::expect_input_error;

std::string from_hex(std::string_view hex) {
  std::string out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  }
  return out;
}

// ------------------------------------------------------------------------------------------
// Files written by VTK 9.1 (python3-vtk9, vtkXMLPolyDataWriter; InformationKey elements
// removed from the XML part to keep them short): a vtkCubeSource (24 points, 6 quads,
// normals) and a vtkSphereSource(4, 4) through vtkStripper (10 points, 4 strips, normals).
// The reference arrays are vtkTriangleFilter's output for the same data.

constexpr std::string_view kVtkCubeBinaryZlib = R"vtk(<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian" header_type="UInt32" compressor="vtkZLibDataCompressor">
 <PolyData>
 <Piece NumberOfPoints="24" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="6">
 <PointData Normals="Normals" TCoords="TCoords">
 <DataArray type="Float32" Name="Normals" NumberOfComponents="3" format="binary" RangeMin="1" RangeMax="1">
 AQAAAACAAAAgAQAAGwAAAA==eF5jYGjYzwAHRLHtSWOD+cSYOyjtAAD4exfp
 </DataArray>
 <DataArray type="Float32" Name="TCoords" NumberOfComponents="2" format="binary" RangeMin="0" RangeMax="1.4142135623730951">
 AQAAAACAAADAAAAAMgAAAA==eF5jYICBBnsGFDYMMzRAxfbDJKFy+5HkoRgsth+NzYBqBkwPzAyC5sOEsboPACD+G+k=
 </DataArray>
 </PointData>
 <CellData>
 </CellData>
 <Points>
 <DataArray type="Float32" Name="Points" NumberOfComponents="3" format="binary" RangeMin="0.8660254037844386" RangeMax="0.8660254037844386">
 AQAAAACAAAAgAQAALAAAAA==eF5jYGDYz4CJ7dFoGNseixg2OWxq0c3HZQ4+ewmZj4uPSy02e1EwAPIUI7k=
 </DataArray>
 </Points>
 <Verts>
 <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 </Verts>
 <Lines>
 <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 </Lines>
 <Strips>
 <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
 AAAAAACAAAAAAAAA
 </DataArray>
 </Strips>
 <Polys>
 <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="0" RangeMax="23">
 AQAAAACAAADAAAAANgAAAA==eF4txUkCQCAAAMCSfQuF///UwcxlQvhFJzdu3Xtw59GzF09evTl79+HLxaerb79+/AFJAAEV
 </DataArray>
 <DataArray type="Int64" Name="offsets" format="binary" RangeMin="4" RangeMax="24">
 AQAAAACAAAAwAAAAGAAAAA==eF5jYYAADijNA6UFoLQIlJaA0gAHMABV
 </DataArray>
 </Polys>
 </Piece>
 </PolyData>
</VTKFile>
)vtk";

constexpr std::string_view kVtkCubeAppendedBase64 = R"vtk(<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
 <PolyData>
 <Piece NumberOfPoints="24" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="6" >
 <PointData Normals="Normals" TCoords="TCoords">
 <DataArray type="Float32" Name="Normals" NumberOfComponents="3" format="appended" RangeMin="1" RangeMax="1" offset="0" >
 </DataArray>
 <DataArray type="Float32" Name="TCoords" NumberOfComponents="2" format="appended" RangeMin="0" RangeMax="1.4142135624" offset="396" >
 </DataArray>
 </PointData>
 <CellData>
 </CellData>
 <Points>
 <DataArray type="Float32" Name="Points" NumberOfComponents="3" format="appended" RangeMin="0.86602540378" RangeMax="0.86602540378" offset="664" >
 </DataArray>
 </Points>
 <Verts>
 <DataArray type="Int64" Name="connectivity" format="appended" RangeMin="" RangeMax="" offset="1060" />
 <DataArray type="Int64" Name="offsets" format="appended" RangeMin="" RangeMax="" offset="1072" />
 </Verts>
 <Lines>
 <DataArray type="Int64" Name="connectivity" format="appended" RangeMin="" RangeMax="" offset="1084" />
 <DataArray type="Int64" Name="offsets" format="appended" RangeMin="" RangeMax="" offset="1096" />
 </Lines>
 <Strips>
 <DataArray type="Int64" Name="connectivity" format="appended" RangeMin="" RangeMax="" offset="1108" />
 <DataArray type="Int64" Name="offsets" format="appended" RangeMin="" RangeMax="" offset="1120" />
 </Strips>
 <Polys>
 <DataArray type="Int64" Name="connectivity" format="appended" RangeMin="" RangeMax="" offset="1132" />
 <DataArray type="Int64" Name="offsets" format="appended" RangeMin="" RangeMax="" offset="1400" />
 </Polys>
 </Piece>
 </PolyData>
 <AppendedData encoding="base64">
   _IAEAAAAAAAAAAIC/AAAAAAAAAAAAAIC/AAAAAAAAAAAAAIC/AAAAAAAAAAAAAIC/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAAAAAACAvwAAAAAAAAAAAACAvwAAAAAAAAAAAACAvwAAAAAAAAAAAACAvwAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgL8AAAAAAAAAAAAAgL8AAAAAAAAAAAAAgL8AAAAAAAAAAAAAgL8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAgD8=wAAAAAAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAgD8AAIA/AACAPwAAAIAAAAAAAACAvwAAAAAAAACAAACAPwAAgL8AAIA/AAAAgAAAAIAAAACAAACAvwAAgL8AAACAAACAvwAAgL8AAAAAAAAAgAAAAAAAAIC/AACAPwAAAIAAAIA/AACAvwAAAIAAAAAAAACAvwAAAAAAAACAAACAPwAAgL8AAIA/AAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/AACAPwAAgD8=IAEAAAAAAAAAAAC/AAAAvwAAAL8AAAC/AAAAvwAAAD8AAAC/AAAAPwAAAL8AAAC/AAAAPwAAAD8AAAA/AAAAvwAAAL8AAAA/AAAAvwAAAD8AAAA/AAAAPwAAAL8AAAA/AAAAPwAAAD8AAAC/AAAAvwAAAL8AAAC/AAAAvwAAAD8AAAA/AAAAvwAAAL8AAAA/AAAAvwAAAD8AAAC/AAAAPwAAAL8AAAC/AAAAPwAAAD8AAAA/AAAAPwAAAL8AAAA/AAAAPwAAAD8AAAC/AAAAvwAAAL8AAAA/AAAAvwAAAL8AAAC/AAAAPwAAAL8AAAA/AAAAPwAAAL8AAAC/AAAAvwAAAD8AAAA/AAAAvwAAAD8AAAC/AAAAPwAAAD8AAAA/AAAAPwAAAD8=AAAAAAAAAAA=AAAAAAAAAAA=AAAAAAAAAAA=AAAAAAAAAAA=AAAAAAAAAAA=AAAAAAAAAAA=wAAAAAAAAAAAAAAAAAAAAAEAAAAAAAAAAwAAAAAAAAACAAAAAAAAAAQAAAAAAAAABgAAAAAAAAAHAAAAAAAAAAUAAAAAAAAACAAAAAAAAAAKAAAAAAAAAAsAAAAAAAAACQAAAAAAAAAMAAAAAAAAAA0AAAAAAAAADwAAAAAAAAAOAAAAAAAAABAAAAAAAAAAEgAAAAAAAAATAAAAAAAAABEAAAAAAAAAFAAAAAAAAAAVAAAAAAAAABcAAAAAAAAAFgAAAAAAAAA=MAAAAAAAAAAEAAAAAAAAAAgAAAAAAAAADAAAAAAAAAAQAAAAAAAAABQAAAAAAAAAGAAAAAAAAAA=
  </AppendedData>
</VTKFile>
)vtk";

constexpr std::string_view kVtkStripsAppendedRawZlib64BigEndianHex =
    "3c56544b46696c6520747970653d22506f6c7944617461222076657273696f6e3d22312e302220627974655f6f726465723d"
    "22426967456e6469616e22206865616465725f747970653d2255496e7436342220636f6d70726573736f723d2276746b5a4c"
    "696244617461436f6d70726573736f72223e0a203c506f6c79446174613e0a203c5069656365204e756d6265724f66506f69"
    "6e74733d22313022204e756d6265724f6656657274733d223022204e756d6265724f664c696e65733d223022204e756d6265"
    "724f665374726970733d223422204e756d6265724f66506f6c79733d223022203e0a203c506f696e7444617461204e6f726d"
    "616c733d224e6f726d616c73223e0a203c44617461417272617920747970653d22466c6f6174333222204e616d653d224e6f"
    "726d616c7322204e756d6265724f66436f6d706f6e656e74733d22332220666f726d61743d22617070656e64656422205261"
    "6e67654d696e3d22302e3939393939393938363534222052616e67654d61783d223122206f66667365743d223022202f3e0a"
    "203c2f506f696e74446174613e0a203c43656c6c446174613e0a203c2f43656c6c446174613e0a203c506f696e74733e0a20"
    "3c44617461417272617920747970653d22466c6f6174333222204e616d653d22506f696e747322204e756d6265724f66436f"
    "6d706f6e656e74733d22332220666f726d61743d22617070656e646564222052616e67654d696e3d22302e34393939393939"
    "39333237222052616e67654d61783d22302e3522206f66667365743d2231313722202f3e0a203c2f506f696e74733e0a203c"
    "56657274733e0a203c44617461417272617920747970653d22496e74363422204e616d653d22636f6e6e6563746976697479"
    "2220666f726d61743d22617070656e646564222052616e67654d696e3d22222052616e67654d61783d2222206f6666736574"
    "3d2232333522202f3e0a203c44617461417272617920747970653d22496e74363422204e616d653d226f6666736574732220"
    "666f726d61743d22617070656e646564222052616e67654d696e3d22222052616e67654d61783d2222206f66667365743d22"
    "32353922202f3e0a203c2f56657274733e0a203c4c696e65733e0a203c44617461417272617920747970653d22496e743634"
    "22204e616d653d22636f6e6e65637469766974792220666f726d61743d22617070656e646564222052616e67654d696e3d22"
    "222052616e67654d61783d2222206f66667365743d2232383322202f3e0a203c44617461417272617920747970653d22496e"
    "74363422204e616d653d226f6666736574732220666f726d61743d22617070656e646564222052616e67654d696e3d222220"
    "52616e67654d61783d2222206f66667365743d2233303722202f3e0a203c2f4c696e65733e0a203c5374726970733e0a203c"
    "44617461417272617920747970653d22496e74363422204e616d653d22636f6e6e65637469766974792220666f726d61743d"
    "22617070656e646564222052616e67654d696e3d22222052616e67654d61783d2222206f66667365743d2233333122202f3e"
    "0a203c44617461417272617920747970653d22496e74363422204e616d653d226f6666736574732220666f726d61743d2261"
    "7070656e646564222052616e67654d696e3d22222052616e67654d61783d2222206f66667365743d2234363222202f3e0a20"
    "3c2f5374726970733e0a203c506f6c79733e0a203c44617461417272617920747970653d22496e74363422204e616d653d22"
    "636f6e6e65637469766974792220666f726d61743d22617070656e646564222052616e67654d696e3d22222052616e67654d"
    "61783d2222206f66667365743d2235313522202f3e0a203c44617461417272617920747970653d22496e74363422204e616d"
    "653d226f6666736574732220666f726d61743d22617070656e646564222052616e67654d696e3d22222052616e67654d6178"
    "3d2222206f66667365743d2235333922202f3e0a203c2f506f6c79733e0a203c2f50696563653e0a203c2f506f6c79446174"
    "613e0a203c417070656e6465644461746120656e636f64696e673d22726177223e0a2020205f000000000000000200000000"
    "00000040000000000000003800000000000000270000000000000026785e63608000fb060638d80f64dbc76ebe0e166740b0"
    "f703b14a496f00886f0f6503002fdf0c98785eb38fdd7c7d3f0303c37e20adf2a537c01e890d125f6a9ef907c4b7476283c4"
    "01b03c17e600000000000000020000000000000040000000000000003800000000000000270000000000000027785e636080"
    "007b0604d80fc47677375f07b1ed1a10ec7d40b6f297de0010df0eca06004a3f0f90785eb3bbbbf9fabe0606867d405aa5a4"
    "37c00e890d125fb23df30f886f87c4068903002ff31cda000000000000000000000000000000400000000000000000000000"
    "0000000000000000000000004000000000000000000000000000000000000000000000004000000000000000000000000000"
    "0000000000000000000040000000000000000000000000000000030000000000000040000000000000000000000000000000"
    "1c000000000000001b000000000000001c785e636040014c509a054ab342697628cd08a539a134330002ff0020785e636000"
    "030e08c5c0c4801db040693628cd0ea53901037c0025785e636040016c509a034a7342694628cd0aa599a134130004620023"
    "0000000000000001000000000000004000000000000000200000000000000015785e636000036e08c52000a545a0b4040003"
    "0f00480000000000000000000000000000004000000000000000000000000000000000000000000000004000000000000000"
    "000a20203c2f417070656e646564446174613e0a3c2f56544b46696c653e0a";

const std::vector<double> kVtkCubePoints = {
    -0.5, -0.5, -0.5, -0.5, -0.5, 0.5,  -0.5, 0.5,  -0.5, -0.5, 0.5,  0.5, 0.5,  -0.5, -0.5, 0.5, -0.5, 0.5,
    0.5,  0.5,  -0.5, 0.5,  0.5,  0.5,  -0.5, -0.5, -0.5, -0.5, -0.5, 0.5, 0.5,  -0.5, -0.5, 0.5, -0.5, 0.5,
    -0.5, 0.5,  -0.5, -0.5, 0.5,  0.5,  0.5,  0.5,  -0.5, 0.5,  0.5,  0.5, -0.5, -0.5, -0.5, 0.5, -0.5, -0.5,
    -0.5, 0.5,  -0.5, 0.5,  0.5,  -0.5, -0.5, -0.5, 0.5,  0.5,  -0.5, 0.5, -0.5, 0.5,  0.5,  0.5, 0.5,  0.5};

const std::vector<int> kVtkCubeTriangles = {0,  1,  2,  3,  2,  1,  4,  6,  5,  7,  5,  6,  8,  10, 9,  11, 9,  10,
                                            12, 13, 14, 15, 14, 13, 16, 18, 17, 19, 17, 18, 20, 21, 22, 23, 22, 21};

const std::vector<double> kVtkCubeNormals = {-1, 0, 0,  -1, 0, 0,  -1, 0,  0, -1, 0,  0, 1, 0,  0,  1, 0,  0,
                                             1,  0, 0,  1,  0, 0,  0,  -1, 0, 0,  -1, 0, 0, -1, 0,  0, -1, 0,
                                             0,  1, 0,  0,  1, 0,  0,  1,  0, 0,  1,  0, 0, 0,  -1, 0, 0,  -1,
                                             0,  0, -1, 0,  0, -1, 0,  0,  1, 0,  0,  1, 0, 0,  1,  0, 0,  1};

const std::vector<double> kVtkStripsPoints = {0,
                                              0,
                                              0.5,
                                              0,
                                              0,
                                              -0.5,
                                              0.433012694,
                                              0,
                                              0.25,
                                              0.433012694,
                                              0,
                                              -0.25,
                                              2.65143812e-17,
                                              0.433012694,
                                              0.25,
                                              2.65143812e-17,
                                              0.433012694,
                                              -0.25,
                                              -0.433012694,
                                              5.30287624e-17,
                                              0.25,
                                              -0.433012694,
                                              5.30287624e-17,
                                              -0.25,
                                              -7.95431435e-17,
                                              -0.433012694,
                                              0.25,
                                              -7.95431435e-17,
                                              -0.433012694,
                                              -0.25};

const std::vector<int> kVtkStripsTriangles = {0, 2, 4, 4, 2, 5, 4, 5, 7, 7, 5, 1, 7, 1, 9, 9, 1, 3, 9, 3, 8, 8, 3, 2,
                                              8, 2, 0, 0, 4, 6, 6, 4, 7, 6, 7, 9, 0, 6, 8, 8, 6, 9, 1, 5, 3, 3, 5, 2};

const std::vector<double> kVtkStripsNormals = {0,
                                               0,
                                               1,
                                               0,
                                               0,
                                               -1,
                                               0.866025388,
                                               0,
                                               0.5,
                                               0.866025388,
                                               0,
                                               -0.5,
                                               5.30287624e-17,
                                               0.866025388,
                                               0.5,
                                               5.30287624e-17,
                                               0.866025388,
                                               -0.5,
                                               -0.866025388,
                                               1.06057525e-16,
                                               0.5,
                                               -0.866025388,
                                               1.06057525e-16,
                                               -0.5,
                                               -1.59086287e-16,
                                               -0.866025388,
                                               0.5,
                                               -1.59086287e-16,
                                               -0.866025388,
                                               -0.5};

// ------------------------------------------------------------------------------------------
// A test-side VTK XML writer, for the layouts the shared data lacks.

std::string base64(std::string_view bytes, bool wrap = false) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += n > 1 ? kAlphabet[(v >> 6) & 63] : '=';
    out += n > 2 ? kAlphabet[v & 63] : '=';
    if (wrap && out.size() % 77 == 76) out += '\n';
  }
  return out;
}

struct Encoding {
  std::string format = "binary";  // ascii, binary, appended
  bool raw = false;               // appended: raw bytes rather than base64
  bool compressed = false;
  bool header64 = false;
  bool big_endian = false;
  std::string point_type = "Float32";
  std::string index_type = "Int32";
  std::size_t block_size = 32768;
  bool joint_base64 = false;   // compressed binary: one base64 run for header and data
  bool wrap_base64 = false;    // newlines inside the base64 text
  bool begin_offsets = false;  // offsets with a leading 0 (count + 1 entries)
  bool normals = false;
};

std::string pack_uint(std::uint64_t v, std::size_t size, bool big_endian) {
  std::string out(size, '\0');
  for (std::size_t i = 0; i < size; ++i) out[big_endian ? size - 1 - i : i] = static_cast<char>((v >> (8 * i)) & 0xFF);
  return out;
}

std::string pack(const std::vector<double>& values, const std::string& type, bool big_endian) {
  std::string out;
  for (const double x : values) {
    std::uint64_t bits = 0;
    std::size_t size = 0;
    if (type == "Float32") {
      bits = std::bit_cast<std::uint32_t>(static_cast<float>(x)), size = 4;
    } else if (type == "Float64") {
      bits = std::bit_cast<std::uint64_t>(x), size = 8;
    } else {
      const auto i = static_cast<std::int64_t>(x);
      size = type.find("8") != std::string::npos    ? 1
             : type.find("16") != std::string::npos ? 2
             : type.find("32") != std::string::npos ? 4
                                                    : 8;
      bits = static_cast<std::uint64_t>(i);
      if (size < 8) bits &= (std::uint64_t{1} << (8 * size)) - 1;
    }
    out += pack_uint(bits, size, big_endian);
  }
  return out;
}

struct Payload {
  std::string header, data;
};

Payload make_payload(const std::string& bytes, const Encoding& e) {
  const std::size_t hs = e.header64 ? 8 : 4;
  if (!e.compressed) return {pack_uint(bytes.size(), hs, e.big_endian), bytes};
  const std::size_t nblocks = (bytes.size() + e.block_size - 1) / e.block_size;
  Payload p;
  std::string sizes;
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::size_t n = std::min(e.block_size, bytes.size() - b * e.block_size);
    uLongf len = compressBound(static_cast<uLong>(n));
    std::string block(len, '\0');
    EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(block.data()), &len,
                        reinterpret_cast<const Bytef*>(bytes.data() + b * e.block_size), static_cast<uLong>(n), 6),
              Z_OK);
    block.resize(len);
    sizes += pack_uint(len, hs, e.big_endian);
    p.data += block;
  }
  p.header = pack_uint(nblocks, hs, e.big_endian) + pack_uint(e.block_size, hs, e.big_endian) +
             pack_uint(bytes.size() % e.block_size, hs, e.big_endian) + sizes;
  return p;
}

class Writer {
 public:
  explicit Writer(Encoding e) : e_(std::move(e)) {}

  std::string array(const std::vector<double>& values, const std::string& type, const std::string& attrs) {
    std::string head = "<DataArray type=\"" + type + "\" " + attrs + " format=\"" + e_.format + "\"";
    if (e_.format == "ascii") {
      std::string text;
      char buf[40];
      for (const double v : values) {
        std::snprintf(buf, sizeof buf, type.rfind("Float", 0) == 0 ? "%.17g " : "%.0f ", v);
        text += buf;
      }
      return head + ">" + text + "</DataArray>\n";
    }
    const Payload p = make_payload(pack(values, type, e_.big_endian), e_);
    if (e_.format == "binary") {
      const std::string text = (e_.compressed && !e_.joint_base64)
                                   ? base64(p.header, e_.wrap_base64) + base64(p.data, e_.wrap_base64)
                                   : base64(p.header + p.data, e_.wrap_base64);
      return head + ">\n" + text + "\n</DataArray>\n";
    }
    const std::size_t offset = appended_.size();
    appended_ += e_.raw ? p.header + p.data : base64(p.header) + base64(p.data);
    return head + " offset=\"" + std::to_string(offset) + "\"/>\n";
  }

  std::string file(const std::vector<double>& points, const std::vector<double>& normals,
                   const std::vector<double>& connectivity, std::vector<double> offsets) {
    const std::size_t count = offsets.size();
    if (e_.begin_offsets) offsets.insert(offsets.begin(), 0.0);
    std::string body;
    if (!normals.empty()) {
      body += "<PointData Normals=\"Normals\">" +
              array(normals, e_.point_type, "Name=\"Normals\" NumberOfComponents=\"3\"") + "</PointData>\n";
    }
    body += "<Points>" + array(points, e_.point_type, "Name=\"Points\" NumberOfComponents=\"3\"") + "</Points>\n";
    body += "<Polys>" + array(connectivity, e_.index_type, "Name=\"connectivity\"") +
            array(offsets, e_.index_type, "Name=\"offsets\"") + "</Polys>\n";
    std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"" +
                      std::string(e_.big_endian ? "BigEndian" : "LittleEndian") + "\" header_type=\"" +
                      (e_.header64 ? "UInt64" : "UInt32") + "\"" +
                      (e_.compressed ? " compressor=\"vtkZLibDataCompressor\"" : "") +
                      ">\n<PolyData>\n<Piece NumberOfPoints=\"" + std::to_string(points.size() / 3) +
                      "\" NumberOfPolys=\"" + std::to_string(count) + "\">\n" + body + "</Piece>\n</PolyData>\n";
    if (e_.format == "appended") {
      out += std::string("<AppendedData encoding=\"") + (e_.raw ? "raw" : "base64") + "\">\n   _" + appended_ +
             "\n</AppendedData>\n";
    }
    return out + "</VTKFile>\n";
  }

 private:
  Encoding e_;
  std::string appended_;
};

std::vector<double> flat(const MatrixX3dR& m) { return {m.data(), m.data() + m.size()}; }

// A mesh's triangles as VTK polygons.
std::string encode(const TriangleMesh& mesh, const Encoding& e) {
  std::vector<double> conn, offsets;
  for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) conn.push_back(mesh.triangles(t, k));
    offsets.push_back(static_cast<double>(conn.size()));
  }
  return Writer(e).file(flat(mesh.vertices), e.normals ? flat(mesh.normals) : std::vector<double>{}, conn, offsets);
}

TriangleMesh femur() {
  static const TriangleMesh mesh = read_vtp(test::data("opensim-models/Geometry/femur_r.vtp"));
  return mesh;
}

// Synthetic unit normals (from the centroid), exactly representable as float.
MatrixX3dR fake_normals(const MatrixX3dR& v) {
  MatrixX3dR n = v.rowwise() - v.colwise().mean();
  for (Eigen::Index i = 0; i < n.rows(); ++i) {
    n.row(i).normalize();
    for (int k = 0; k < 3; ++k) n(i, k) = static_cast<float>(n(i, k));
  }
  return n;
}

// Counts NumberOfPoints / NumberOfPolys / connectivity sizes straight from the text, as an
// independent check of the reader on the shared files.
std::uint64_t attribute_sum(const std::string& text, const std::string& name) {
  std::uint64_t sum = 0;
  const std::string key = name + "=\"";
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    sum += std::stoull(text.substr(at + key.size(), 24));
  }
  return sum;
}

// ------------------------------------------------------------------------------------------

TEST(Vtp, EveryVtpInTheSharedDataReads) {
  // Primitive shapes (unit size) and floors, not bones: allowed up to 3 m.
  const std::set<std::string> primitives = {
      "Cube.vtp",  "treadmill.vtp", "checkered_floor.vtp", "arrow.vtp", "axes.vtp",    "box.vtp",
      "com.vtp",   "cone.vtp",      "cylinder.vtp",        "line.vtp",  "outline.vtp", "plane.vtp",
      "sphere.vtp"};
  // Only line segments (<Lines>), no surface.
  const std::set<std::string> lines_only = {"axes.vtp", "line.vtp", "outline.vtp"};
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(test::data_dir())) {
    if (entry.is_regular_file() && entry.path().extension() == ".vtp") files.push_back(entry.path());
  }
  // 317 in the classic models, 33 more with the field models (MoBL-ARMS's geometry).
  ASSERT_GE(files.size(), 350u) << "the shared data should hold at least 350 .vtp files";
  double seconds = 0.0;
  std::size_t triangles = 0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const auto t0 = std::chrono::steady_clock::now();
    const TriangleMesh mesh = read_mesh(file);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    triangles += static_cast<std::size_t>(mesh.triangles.rows());
    std::ifstream in(file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(static_cast<std::uint64_t>(mesh.vertices.rows()), attribute_sum(text, "NumberOfPoints"));
    const std::string name = file.filename().string();
    if (lines_only.count(name)) {
      EXPECT_EQ(mesh.triangles.rows(), 0);
    } else {
      // Each polygon gives at least one triangle.
      EXPECT_GE(static_cast<std::uint64_t>(mesh.triangles.rows()),
                attribute_sum(text, "NumberOfPolys") + attribute_sum(text, "NumberOfStrips"));
      EXPECT_GT(mesh.triangles.rows(), 0);
    }
    if (mesh.triangles.size()) {
      EXPECT_GE(mesh.triangles.minCoeff(), 0);
      EXPECT_LT(mesh.triangles.maxCoeff(), mesh.vertices.rows());
    }
    EXPECT_TRUE(mesh.vertices.allFinite());
    const auto box = bounding_box(mesh);
    ASSERT_FALSE(box.isEmpty());
    EXPECT_LT(box.sizes().maxCoeff(), primitives.count(name) ? 3.0 : 1.0);
    if (mesh.normals.rows() > 0) {  // MoBL-ARMS's meshes carry point normals; the classic ones none
      EXPECT_EQ(mesh.normals.rows(), mesh.vertices.rows());
      EXPECT_TRUE(mesh.normals.allFinite());
    }
  }
  std::cout << "[ info     ] read " << files.size() << " .vtp files (" << triangles << " triangles) in "
            << seconds * 1000 << " ms\n";
}

TEST(Vtp, KnownCounts) {
  // Counted from the files: NumberOfPoints, NumberOfPolys and the last offset.
  const auto femur_r = read_vtp(test::data("opensim-models/Geometry/femur_r.vtp"));
  EXPECT_EQ(femur_r.vertices.rows(), 456);
  EXPECT_EQ(femur_r.triangles.rows(), 908);  // 908 triangles, last offset 2724
  EXPECT_EQ(femur_r.vertices(0, 0), static_cast<double>(-0.002485f));
  EXPECT_EQ(femur_r.vertices(0, 1), static_cast<double>(0.016259f));
  EXPECT_EQ(femur_r.vertices(0, 2), static_cast<double>(-0.015792f));

  // 6 quads "0 1 3 2 / 4 6 7 5 / ..." (Int64, header_type UInt32, no compressed arrays).
  const auto block = read_vtp(test::data("opensim-models/Geometry/big_block_centered.vtp"));
  EXPECT_EQ(block.vertices.rows(), 24);
  ASSERT_EQ(block.triangles.rows(), 12);
  EXPECT_EQ(block.triangles.row(0), Eigen::RowVector3i(0, 1, 3));  // fan of 0 1 3 2
  EXPECT_EQ(block.triangles.row(1), Eigen::RowVector3i(0, 3, 2));
  EXPECT_EQ(block.triangles.row(2), Eigen::RowVector3i(4, 6, 7));

  // 4891 points, 9680 polys, last offset 29040 = 3 x 9680.
  const auto ribs = read_vtp(test::data("opensim-models/Geometry/hat_ribs_scap.vtp"));
  EXPECT_EQ(ribs.vertices.rows(), 4891);
  EXPECT_EQ(ribs.triangles.rows(), 9680);

  // 63 points, 56 polygons of mixed size, last offset 218: 218 - 2 x 56 = 106 triangles.
  const auto cone = read_vtp(test::data("opensim-models/Geometry/ConePendulum.vtp"));
  EXPECT_EQ(cone.vertices.rows(), 63);
  EXPECT_EQ(cone.triangles.rows(), 106);
}

TEST(Vtp, VtkWrittenBinaryZlibCube) {
  const auto mesh = parse_vtp(kVtkCubeBinaryZlib, "cube.vtp");
  ASSERT_EQ(mesh.vertices.rows(), 24);
  ASSERT_EQ(mesh.normals.rows(), 24);
  for (int i = 0; i < 72; ++i) {
    EXPECT_EQ(mesh.vertices.data()[i], static_cast<float>(kVtkCubePoints[i]));
    EXPECT_EQ(mesh.normals.data()[i], static_cast<float>(kVtkCubeNormals[i]));
  }
  // vtkTriangleFilter splits each quad along the other diagonal than a fan does: compare the
  // quads (the corner set of each triangle pair) and the winding (face normal direction).
  ASSERT_EQ(mesh.triangles.rows(), 12);
  for (int q = 0; q < 6; ++q) {
    std::set<int> ours, theirs;
    Eigen::Vector3d n_ours = Eigen::Vector3d::Zero(), n_theirs = Eigen::Vector3d::Zero();
    for (int t = 2 * q; t < 2 * q + 2; ++t) {
      Eigen::Vector3d a[3], b[3];
      for (int k = 0; k < 3; ++k) {
        ours.insert(mesh.triangles(t, k));
        theirs.insert(kVtkCubeTriangles[3 * t + k]);
        a[k] = mesh.vertices.row(mesh.triangles(t, k)).transpose();
        const int j = kVtkCubeTriangles[3 * t + k];
        b[k] = {kVtkCubePoints[3 * j], kVtkCubePoints[3 * j + 1], kVtkCubePoints[3 * j + 2]};
      }
      n_ours += (a[1] - a[0]).cross(a[2] - a[0]);
      n_theirs += (b[1] - b[0]).cross(b[2] - b[0]);
    }
    EXPECT_EQ(ours, theirs) << "quad " << q;
    EXPECT_GT(n_ours.dot(n_theirs), 0.0) << "quad " << q;
  }
}

TEST(Vtp, VtkWrittenAppendedBase64Cube) {
  const auto a = parse_vtp(kVtkCubeAppendedBase64, "cube_appended.vtp");
  const auto b = parse_vtp(kVtkCubeBinaryZlib, "cube.vtp");
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.triangles, b.triangles);
}

TEST(Vtp, VtkWrittenRawZlibUInt64BigEndianStrips) {
  // Appended raw, zlib in 64-byte blocks, UInt64 headers, big-endian, triangle strips.
  const auto mesh = parse_vtp(from_hex(kVtkStripsAppendedRawZlib64BigEndianHex), "strips.vtp");
  ASSERT_EQ(mesh.vertices.rows(), 10);
  ASSERT_EQ(mesh.normals.rows(), 10);
  for (int i = 0; i < 30; ++i) {
    EXPECT_EQ(mesh.vertices.data()[i], static_cast<float>(kVtkStripsPoints[i]));
    EXPECT_EQ(mesh.normals.data()[i], static_cast<float>(kVtkStripsNormals[i]));
  }
  // Strips decompose exactly as VTK does, winding included.
  ASSERT_EQ(mesh.triangles.rows(), 16);
  for (int i = 0; i < 48; ++i) EXPECT_EQ(mesh.triangles.data()[i], kVtkStripsTriangles[i]) << "entry " << i;
}

struct Variant {
  const char* name;
  Encoding encoding;
};

class VtpReencoded : public ::testing::TestWithParam<Variant> {};

TEST_P(VtpReencoded, EqualsTheAsciiOriginal) {
  TriangleMesh original = femur();
  Encoding e = GetParam().encoding;
  if (e.normals) original.normals = fake_normals(original.vertices);
  const std::string file = encode(original, e);
  const auto mesh = parse_vtp(file, std::string(GetParam().name) + ".vtp");
  EXPECT_EQ(mesh.vertices, original.vertices);
  EXPECT_EQ(mesh.triangles, original.triangles);
  if (e.normals) {
    EXPECT_EQ(mesh.normals, original.normals);
  } else {
    EXPECT_EQ(mesh.normals.rows(), 0);
  }
}

Encoding with(std::function<void(Encoding&)> f) {
  Encoding e;
  f(e);
  return e;
}

INSTANTIATE_TEST_SUITE_P(
    Layouts, VtpReencoded,
    ::testing::Values(
        Variant{"binary", with([](Encoding&) {})},
        Variant{"binary_zlib", with([](Encoding& e) { e.compressed = true; })},
        Variant{"binary_zlib_one_base64_run", with([](Encoding& e) { e.compressed = true, e.joint_base64 = true; })},
        Variant{"binary_zlib_blocks_uint64_bigendian", with([](Encoding& e) {
                  e.compressed = true, e.block_size = 1000, e.header64 = true, e.big_endian = true;
                })},
        // 456 x 3 x 4 = 5472 bytes = 8 x 684: the last block is full (lastblocksize 0).
        Variant{"binary_zlib_full_last_block", with([](Encoding& e) { e.compressed = true, e.block_size = 684; })},
        Variant{"binary_uint64_bigendian_float64_int64", with([](Encoding& e) {
                  e.header64 = true, e.big_endian = true, e.point_type = "Float64", e.index_type = "Int64";
                })},
        Variant{"binary_wrapped_lines",
                with([](Encoding& e) { e.wrap_base64 = true, e.compressed = true, e.block_size = 2000; })},
        Variant{"binary_uint16_indices", with([](Encoding& e) { e.index_type = "UInt16"; })},
        Variant{"binary_int16_indices_bigendian",
                with([](Encoding& e) { e.index_type = "Int16", e.big_endian = true; })},
        Variant{"binary_uint32_indices", with([](Encoding& e) { e.index_type = "UInt32"; })},
        Variant{"binary_uint64_indices", with([](Encoding& e) { e.index_type = "UInt64", e.header64 = true; })},
        Variant{"appended_raw", with([](Encoding& e) { e.format = "appended", e.raw = true; })},
        Variant{"appended_raw_zlib_blocks", with([](Encoding& e) {
                  e.format = "appended", e.raw = true, e.compressed = true, e.block_size = 777;
                })},
        Variant{"appended_raw_uint64_bigendian_normals", with([](Encoding& e) {
                  e.format = "appended", e.raw = true, e.header64 = true, e.big_endian = true, e.normals = true;
                })},
        Variant{"appended_base64", with([](Encoding& e) { e.format = "appended"; })},
        Variant{"appended_base64_zlib_uint64_bigendian", with([](Encoding& e) {
                  e.format = "appended", e.compressed = true, e.header64 = true, e.big_endian = true,
                  e.block_size = 4096;
                })},
        Variant{"appended_base64_zlib_normals_float64", with([](Encoding& e) {
                  e.format = "appended", e.compressed = true, e.normals = true, e.point_type = "Float64";
                })},
        Variant{"binary_zlib_normals", with([](Encoding& e) { e.compressed = true, e.normals = true; })},
        Variant{"ascii_float64_int64_begin_offsets", with([](Encoding& e) {
                  e.format = "ascii", e.point_type = "Float64", e.index_type = "Int64", e.begin_offsets = true;
                })},
        Variant{"ascii_normals", with([](Encoding& e) { e.format = "ascii", e.normals = true; })}),
    [](const ::testing::TestParamInfo<Variant>& param_info) { return std::string(param_info.param.name); });

TEST(Vtp, EightBitIndicesOnASmallMesh) {
  const auto block = read_vtp(test::data("opensim-models/Geometry/big_block_centered.vtp"));
  for (const char* type : {"Int8", "UInt8"}) {
    for (const bool compressed : {false, true}) {
      SCOPED_TRACE(std::string(type) + (compressed ? " zlib" : ""));
      const auto mesh = parse_vtp(
          encode(block, with([&](Encoding& e) { e.index_type = type, e.compressed = compressed; })), "small.vtp");
      EXPECT_EQ(mesh.vertices, block.vertices);
      EXPECT_EQ(mesh.triangles, block.triangles);
    }
  }
}

// A handwritten ASCII file: points p0..p5 and the given cells.
std::string ascii_file(const std::string& cells, int num_polys, int num_strips, const std::string& extra = "") {
  return "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\"><PolyData>"
         "<Piece NumberOfPoints=\"6\" NumberOfPolys=\"" +
         std::to_string(num_polys) + "\" NumberOfStrips=\"" + std::to_string(num_strips) + "\">" + extra +
         "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">"
         "0 0 0  1 0 0  1 1 0  0 1 0  2 0 0  2 1 0</DataArray></Points>" +
         cells + "</Piece></PolyData></VTKFile>";
}

std::string cells(const char* element, const std::string& conn, const std::string& offsets,
                  const char* type = "Int32") {
  return std::string("<") + element + "><DataArray type=\"" + type + "\" Name=\"connectivity\" format=\"ascii\">" +
         conn + "</DataArray><DataArray type=\"" + type + "\" Name=\"offsets\" format=\"ascii\">" + offsets +
         "</DataArray></" + element + ">";
}

TEST(Vtp, PolygonsAreFanTriangulatedAndShortOnesDropped) {
  // A pentagon, a line-like 2-gon (dropped), a triangle.
  const auto mesh = parse_vtp(ascii_file(cells("Polys", "0 1 4 5 2  3 0  2 3 0", "5 7 10"), 3, 0), "fan.vtp");
  ASSERT_EQ(mesh.triangles.rows(), 4);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(0, 1, 4));
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(0, 4, 5));
  EXPECT_EQ(mesh.triangles.row(2), Eigen::RowVector3i(0, 5, 2));
  EXPECT_EQ(mesh.triangles.row(3), Eigen::RowVector3i(2, 3, 0));
}

TEST(Vtp, StripsAlternateWindingAndVertsLinesAreIgnored) {
  const std::string extra_cells = cells("Verts", "0 1", "1 2") + cells("Lines", "0 1 2", "3");
  const auto mesh = parse_vtp(
      ascii_file(extra_cells + cells("Strips", "0 1 3 2 4", "5") + cells("Polys", "1 4 5", "3"), 1, 1), "strip.vtp");
  ASSERT_EQ(mesh.triangles.rows(), 4);
  EXPECT_EQ(mesh.triangles.row(0), Eigen::RowVector3i(1, 4, 5));  // Polys come first
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(0, 1, 3));
  EXPECT_EQ(mesh.triangles.row(2), Eigen::RowVector3i(3, 1, 2));
  EXPECT_EQ(mesh.triangles.row(3), Eigen::RowVector3i(3, 2, 4));
}

TEST(Vtp, SeveralPiecesAreConcatenated) {
  const std::string piece =
      "<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" "
      "format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray></Points>" +
      cells("Polys", "0 1 2", "3") + "</Piece>";
  const auto mesh =
      parse_vtp("<VTKFile type=\"PolyData\"><PolyData>" + piece + piece + "</PolyData></VTKFile>", "two.vtp");
  ASSERT_EQ(mesh.vertices.rows(), 6);
  ASSERT_EQ(mesh.triangles.rows(), 2);
  EXPECT_EQ(mesh.triangles.row(1), Eigen::RowVector3i(3, 4, 5));
}

TEST(Vtp, NormalsByAttributeOrByName) {
  const std::string normals =
      "<DataArray type=\"Float32\" Name=\"%\" NumberOfComponents=\"3\" format=\"ascii\">"
      "0 0 1 0 0 1 0 0 1 0 0 1 0 0 1 0 0 -1</DataArray>";
  const auto named = [&](const std::string& n) { return std::regex_replace(normals, std::regex("%"), n); };
  const std::string polys = cells("Polys", "0 1 2", "3");
  // The Normals attribute names the array.
  auto mesh = parse_vtp(
      ascii_file(polys, 1, 0, "<PointData Normals=\"nrm\">" + named("other") + named("nrm") + "</PointData>"), "a.vtp");
  ASSERT_EQ(mesh.normals.rows(), 6);
  EXPECT_EQ(mesh.normals(5, 2), -1.0);
  // No attribute: an array named Normals.
  mesh = parse_vtp(ascii_file(polys, 1, 0, "<PointData>" + named("Normals") + "</PointData>"), "b.vtp");
  EXPECT_EQ(mesh.normals.rows(), 6);
  // Neither: no normals (TCoords and other arrays are not normals).
  mesh = parse_vtp(ascii_file(polys, 1, 0, "<PointData TCoords=\"t\">" + named("t") + "</PointData>"), "c.vtp");
  EXPECT_EQ(mesh.normals.rows(), 0);
  // Non-finite normals are dropped, the mesh is kept.
  mesh = parse_vtp(
      ascii_file(polys, 1, 0,
                 "<PointData>" + std::regex_replace(named("Normals"), std::regex("-1"), "nan") + "</PointData>"),
      "d.vtp");
  EXPECT_EQ(mesh.normals.rows(), 0);
  EXPECT_EQ(mesh.triangles.rows(), 1);
  // A normals array of the wrong size is an error.
  expect_input_error(
      [&] {
        parse_vtp(
            ascii_file(polys, 1, 0,
                       "<PointData>" + std::regex_replace(named("Normals"), std::regex("0 0 -1"), "") + "</PointData>"),
            "e.vtp");
      },
      "normal components");
}

// ------------------------------------------------------------------------------------------
// Malformed input.

// One Float32 point array (3 points) in raw appended data, given as bytes, and one triangle.
std::string appended_points(const std::string& payload, bool compressed, const std::string& header_type = "UInt32") {
  return "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" header_type=\"" + header_type + "\"" +
         (compressed ? " compressor=\"vtkZLibDataCompressor\"" : "") +
         "><PolyData><Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points><DataArray type=\"Float32\" "
         "NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/></Points>" +
         cells("Polys", "0 1 2", "3") + "</Piece></PolyData><AppendedData encoding=\"raw\">_" + payload +
         "</AppendedData></VTKFile>";
}

std::string u32(std::uint32_t v) { return pack_uint(v, 4, false); }

std::string nine_floats() { return pack({0, 0, 0, 1, 0, 0, 0, 1, 0}, "Float32", false); }

std::string zlib(const std::string& bytes) {
  uLongf len = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(len, '\0');
  compress2(reinterpret_cast<Bytef*>(out.data()), &len, reinterpret_cast<const Bytef*>(bytes.data()),
            static_cast<uLong>(bytes.size()), 6);
  out.resize(len);
  return out;
}

TEST(VtpMalformed, HandcraftedAppendedPayloadsAreValidWhenHonest) {
  // The baselines the lying variants below start from.
  EXPECT_EQ(parse_vtp(appended_points(u32(36) + nine_floats(), false), "ok.vtp").vertices(1, 0), 1.0);
  const std::string z = zlib(nine_floats());
  EXPECT_EQ(parse_vtp(appended_points(u32(1) + u32(36) + u32(36) + u32(static_cast<std::uint32_t>(z.size())) + z, true),
                      "ok.vtp")
                .vertices(2, 1),
            1.0);
}

TEST(VtpMalformed, LyingSizes) {
  const std::string z = zlib(nine_floats());
  const auto zs = static_cast<std::uint32_t>(z.size());
  expect_input_error([&] { parse_vtp(appended_points(u32(0xFFFFFFF0u) + nine_floats(), false), "x.vtp"); },
                     "claims 4294967280 bytes");
  expect_input_error([&] { parse_vtp(appended_points(u32(24) + nine_floats(), false), "x.vtp"); },
                     "expected 3 x NumberOfPoints = 9 values, got 6");
  expect_input_error([&] { parse_vtp(appended_points(u32(35) + nine_floats(), false), "x.vtp"); },
                     "not a whole number");
  // Compressed: absurd block count, absurd ratio, compressed sizes beyond the data, a size
  // that does not match what the stream inflates to, last block larger than a block.
  expect_input_error(
      [&] { parse_vtp(appended_points(u32(0x7FFFFFFF) + u32(36) + u32(36) + u32(zs) + z, true), "x.vtp"); },
      "blocks, more than");
  expect_input_error(
      [&] { parse_vtp(appended_points(u32(1) + u32(0xFFFFFFF0u) + u32(0) + u32(zs) + z, true), "x.vtp"); },
      "more than zlib can");
  expect_input_error(
      [&] { parse_vtp(appended_points(u32(1) + u32(36) + u32(36) + u32(zs + 1000) + z, true), "x.vtp"); },
      "more compressed bytes");
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(40) + u32(40) + u32(zs) + z, true), "x.vtp"); },
                     "inflates to 36 bytes, but the header says 40");
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(30) + u32(30) + u32(zs) + z, true), "x.vtp"); },
                     "inflates to more than 30");
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(36) + u32(37) + u32(zs) + z, true), "x.vtp"); },
                     "last block size");
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(0) + u32(0) + u32(zs) + z, true), "x.vtp"); },
                     "block size of 0");
  // Corrupt and truncated zlib streams.
  std::string bad = z;
  bad[0] = static_cast<char>(bad[0] ^ 0xFF);  // the zlib header byte: "incorrect header check"
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(36) + u32(36) + u32(zs) + bad, true), "x.vtp"); },
                     "compressed block 0");
  expect_input_error(
      [&] {
        parse_vtp(appended_points(u32(1) + u32(36) + u32(36) + u32(zs - 4) + z.substr(0, zs - 4), true), "x.vtp");
      },
      "truncated");
  // Truncated headers.
  expect_input_error([&] { parse_vtp(appended_points("\x01\x00", false), "x.vtp"); }, "truncated in the header");
  expect_input_error([&] { parse_vtp(appended_points(u32(1) + u32(36), true), "x.vtp"); }, "compression header");
  expect_input_error(
      [&] { parse_vtp(appended_points(pack_uint(36, 8, false).substr(0, 7), false, "UInt64"), "x.vtp"); }, "truncated");
}

TEST(VtpMalformed, ArraysSharingAppendedBytesCannotMultiplyTheOutput) {
  // 83334 points of zeros (1000008 bytes) deflate to about 1 kB. One piece reading them is
  // fine; pieces that all point at the same bytes would turn a small file into gigabytes.
  const std::string zeros(83334 * 12, '\0');
  const std::string z = zlib(zeros);
  const std::string payload = u32(1) + u32(static_cast<std::uint32_t>(zeros.size())) +
                              u32(static_cast<std::uint32_t>(zeros.size())) +
                              u32(static_cast<std::uint32_t>(z.size())) + z;
  const auto file = [&](int pieces) {
    std::string body;
    for (int i = 0; i < pieces; ++i) {
      body +=
          "<Piece NumberOfPoints=\"83334\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" "
          "format=\"appended\" offset=\"0\"/></Points></Piece>";
    }
    return "<VTKFile type=\"PolyData\" compressor=\"vtkZLibDataCompressor\"><PolyData>" + body +
           "</PolyData><AppendedData encoding=\"raw\">_" + payload + "</AppendedData></VTKFile>";
  };
  EXPECT_EQ(parse_vtp(file(1), "one.vtp").vertices.rows(), 83334);
  expect_input_error([&] { parse_vtp(file(1000), "many.vtp"); }, "more bytes than a file of this size can hold");
}

TEST(VtpMalformed, AppendedOffsetsAndMarkers) {
  const std::string good = encode(femur(), with([](Encoding& e) { e.format = "appended", e.raw = true; }));
  ASSERT_NO_THROW(parse_vtp(good, "good.vtp"));
  expect_input_error(
      [&] { parse_vtp(std::regex_replace(good, std::regex("offset=\"0\""), "offset=\"99999999\""), "x.vtp"); },
      "past the end of <AppendedData>");
  // An offset inside another array: the header read there does not fit.
  expect_input_error([&] { parse_vtp(std::regex_replace(good, std::regex("offset=\"0\""), "offset=\"5\""), "x.vtp"); },
                     "x.vtp");
  expect_input_error([&] { parse_vtp(std::regex_replace(good, std::regex("offset=\"0\""), "offset=\"-4\""), "x.vtp"); },
                     "offset=\"N\"");
  expect_input_error([&] { parse_vtp(std::regex_replace(good, std::regex("offset=\"0\""), "offset=\"\""), "x.vtp"); },
                     "offset=\"N\"");
  std::string no_marker = good;
  no_marker.erase(no_marker.find("   _"), 4);
  expect_input_error([&] { parse_vtp(no_marker, "x.vtp"); }, "expected '_'");
  expect_input_error([&] { parse_vtp(good.substr(0, good.find("</AppendedData>")), "x.vtp"); }, "no </AppendedData>");
  expect_input_error(
      [&] { parse_vtp(std::regex_replace(good, std::regex("encoding=\"raw\""), "encoding=\"hex\""), "x.vtp"); },
      "encoding must be raw or base64");
  const std::string no_appended = encode(femur(), with([](Encoding& e) { e.format = "ascii"; }));
  expect_input_error(
      [&] {
        parse_vtp(std::regex_replace(no_appended, std::regex("format=\"ascii\""), "format=\"appended\""), "x.vtp");
      },
      "no <AppendedData>");
}

TEST(VtpMalformed, Base64) {
  const std::string good = encode(femur(), with([](Encoding& e) { e.compressed = true; }));
  ASSERT_NO_THROW(parse_vtp(good, "good.vtp"));
  // Truncate the base64 text of the first array (points) to half.
  const auto start = good.find(">\n", good.find("Name=\"Points\"")) + 2;
  const auto end = good.find("\n</DataArray>", start);
  std::string truncated = good;
  truncated.erase(start + (end - start) / 2, (end - start) / 2);
  expect_input_error([&] { parse_vtp(truncated, "x.vtp"); }, "Points");
  std::string bad_char = good;
  bad_char[start + 10] = '!';
  expect_input_error([&] { parse_vtp(bad_char, "x.vtp"); }, "not base64");
  std::string bad_pad = good;
  bad_pad[start + 8] = '=';
  expect_input_error([&] { parse_vtp(bad_pad, "x.vtp"); }, "padding");
  std::string empty = good;
  empty.erase(start, end - start);
  expect_input_error([&] { parse_vtp(empty, "x.vtp"); }, "ends early");
}

TEST(VtpMalformed, BadIndicesAndOffsets) {
  const auto polys = [](const std::string& conn, const std::string& offs, int n = 2) {
    return ascii_file(cells("Polys", conn, offs), n, 0);
  };
  ASSERT_NO_THROW(parse_vtp(polys("0 1 2 2 3 0", "3 6"), "ok.vtp"));
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 6", "3 6"), "x.vtp"); },
                     "point index 6 (entry 5) is out of range");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 -1 0", "3 6"), "x.vtp"); }, "point index -1");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 0", "3 7"), "x.vtp"); }, "at most the connectivity's length (6)");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 0", "4 3"), "x.vtp"); }, "at least the previous offset");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 0", "-3 6"), "x.vtp"); }, "at least the previous offset");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 0", "3 6", 3), "x.vtp"); }, "expected 3 offsets");
  expect_input_error([&] { parse_vtp(polys("0 1 2 2 3 0", "1 3 6"), "x.vtp"); }, "expected 2 offsets");
  expect_input_error([&] { parse_vtp(polys("0 1 2.5 2 3 0", "3 6"), "x.vtp"); }, "expected an integer");
  expect_input_error([&] { parse_vtp(polys("0 1 99999999999999999999 2 3 0", "3 6"), "x.vtp"); },
                     "expected an integer");
  expect_input_error([&] { parse_vtp(ascii_file(cells("Polys", "0 1 2", "3", "Float32"), 1, 0), "x.vtp"); },
                     "integer type");
  expect_input_error([&] { parse_vtp(ascii_file("", 1, 0), "x.vtp"); }, "no <Polys>");
  expect_input_error([&] { parse_vtp(ascii_file("<Polys></Polys>", 1, 0), "x.vtp"); }, "connectivity");
  // UInt64 beyond int64.
  const std::string big = encode(femur(), with([](Encoding& e) { e.index_type = "UInt64"; }));
  auto mesh = femur();
  mesh.triangles(0, 0) = -1;  // packs as 2^64 - 1
  expect_input_error([&] { parse_vtp(encode(mesh, with([](Encoding& e) { e.index_type = "UInt64"; })), "x.vtp"); },
                     "too large");
  ASSERT_NO_THROW(parse_vtp(big, "ok.vtp"));
}

TEST(VtpMalformed, Structure) {
  const std::string good = ascii_file(cells("Polys", "0 1 2", "3"), 1, 0);
  ASSERT_NO_THROW(parse_vtp(good, "ok.vtp"));
  const auto replaced = [&](const char* from, const char* to) {
    return std::regex_replace(good, std::regex(from), to);
  };
  expect_input_error([&] { parse_vtp("not xml at all <", "x.vtp"); }, "x.vtp");
  expect_input_error([&] { parse_vtp("<Other/>", "x.vtp"); }, "<VTKFile>");
  expect_input_error([&] { parse_vtp(replaced("PolyData\"", "UnstructuredGrid\""), "x.vtp"); }, "type=\"PolyData\"");
  expect_input_error([&] { parse_vtp(replaced("LittleEndian", "MiddleEndian"), "x.vtp"); }, "byte_order");
  expect_input_error([&] { parse_vtp(replaced("byte_order", "header_type=\"UInt16\" byte_order"), "x.vtp"); },
                     "header_type");
  expect_input_error([&] { parse_vtp(replaced("NumberOfPoints=\"6\"", "NumberOfPoints=\"7\""), "x.vtp"); },
                     "expected 3 x NumberOfPoints = 21");
  expect_input_error([&] { parse_vtp(replaced("NumberOfPoints=\"6\"", "NumberOfPoints=\"-6\""), "x.vtp"); },
                     "non-negative integer");
  expect_input_error([&] { parse_vtp(replaced("NumberOfPoints=\"6\"", "NumberOfPoints=\"99999999999\""), "x.vtp"); },
                     "too many points");
  expect_input_error([&] { parse_vtp(replaced("NumberOfComponents=\"3\"", "NumberOfComponents=\"2\""), "x.vtp"); },
                     "NumberOfComponents=\"3\"");
  expect_input_error([&] { parse_vtp(replaced("Float32", "Float16"), "x.vtp"); },
                     "unsupported DataArray type \"Float16\"");
  expect_input_error([&] { parse_vtp(replaced("format=\"ascii\">0 0 0", "format=\"hex\">0 0 0"), "x.vtp"); },
                     "unsupported DataArray format");
  expect_input_error([&] { parse_vtp(replaced("1 1 0  0 1 0", "1 1 0  0 one 0"), "x.vtp"); },
                     "expected a number, got \"one\"");
  expect_input_error([&] { parse_vtp(replaced("1 1 0  0 1 0", "1 1 0  0 nan 0"), "x.vtp"); }, "not finite");
  expect_input_error([&] { parse_vtp(replaced("1 1 0  0 1 0", "1 1 0  0 1e39 0"), "x.vtp"); }, "not finite");
  expect_input_error([&] { parse_vtp(replaced("<Points>.*</Points>", ""), "x.vtp"); }, "no <Points><DataArray>");
  expect_input_error([&] { parse_vtp("<VTKFile type=\"PolyData\"/>", "x.vtp"); }, "<PolyData>");
  // A compressor that is not zlib is an error only where binary data needs it.
  const std::string lz4 = std::regex_replace(encode(femur(), with([](Encoding& e) { e.compressed = true; })),
                                             std::regex("vtkZLibDataCompressor"), "vtkLZ4DataCompressor");
  expect_input_error([&] { parse_vtp(lz4, "x.vtp"); }, "vtkLZ4DataCompressor");
  EXPECT_NO_THROW(parse_vtp(replaced("byte_order", "compressor=\"vtkLZ4DataCompressor\" byte_order"), "ok.vtp"));
  // Files that do not exist.
  expect_input_error([] { read_vtp("/nonexistent/femur.vtp"); }, "cannot open");
  expect_input_error([] { read_vtp(test::data("opensim-models/Geometry")); }, "is a folder");
}

TEST(VtpMalformed, EveryTruncationOfACompressedFileIsAnInputError) {
  // Cheap exhaustive robustness check on a small file: every prefix either parses or throws
  // InputError (a crash or another exception fails the test).
  const std::string file =
      encode(read_vtp(test::data("opensim-models/Geometry/big_block_centered.vtp")),
             with([](Encoding& e) { e.format = "appended", e.raw = true, e.compressed = true, e.block_size = 64; }));
  for (std::size_t n = 0; n < file.size(); ++n) {
    try {
      parse_vtp(std::string_view(file).substr(0, n), "prefix.vtp");
    } catch (const InputError&) {
    }
  }
}

TEST(VtpFuzzCorpus, ValidOnesParseHostileOnesAreInputErrors) {
  // Files named valid-* must parse; every other one is a hostile input that must be rejected
  // with an InputError (a crash, another exception or silent acceptance fails).
  for (const fs::path& file : test::fuzz_corpus("vtp")) {
    SCOPED_TRACE(file.string());
    const bool valid = test::must_be_read(file);
    try {
      const auto mesh = parse_vtp(read_file_bytes(file), file);
      if (mesh.triangles.size()) {
        EXPECT_GE(mesh.triangles.minCoeff(), 0);
        EXPECT_LT(mesh.triangles.maxCoeff(), mesh.vertices.rows());
      }
      EXPECT_TRUE(valid) << "a hostile input was accepted";
    } catch (const InputError& e) {
      EXPECT_FALSE(valid) << e.what();
    }
  }
}

}  // namespace
}  // namespace osimskin::io
