#pragma once
/// Test assets written as text by the CLI tests of scenes with objects.

namespace warpcheck::test {

// The cube [-1, 1]^3 as OBJ (8 vertices, 12 triangles, z up as written).
inline constexpr const char* kCubeObj = R"(# unit cube
v -1 -1 -1
v  1 -1 -1
v -1  1 -1
v  1  1 -1
v -1 -1  1
v  1 -1  1
v -1  1  1
v  1  1  1
f 1 3 4
f 1 4 2
f 5 6 8
f 5 8 7
f 1 2 6
f 1 6 5
f 3 7 8
f 3 8 4
f 1 5 7
f 1 7 3
f 2 4 8
f 2 8 6
)";

}  // namespace warpcheck::test
