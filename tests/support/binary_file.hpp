#pragma once
// Plain values to and from the benchmarks' and tests' cache files, as the host lays them out:
// the caches are rebuilt by the machine that reads them, never shared.

#include <fstream>

namespace cavemap::test {

template <class T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}

// False when the file ends (or fails) before sizeof(T) bytes.
template <class T>
bool get(std::ifstream& in, T& v) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&v), sizeof v));
}

}  // namespace cavemap::test
