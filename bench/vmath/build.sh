#!/bin/sh
# Builds the vector-math comparison into /tmp/vmath_compare and runs it. The project's flags: -O2 and
# no floating-point contraction; only the ISA units get -mavx2 / -mavx512f.
set -e
here=$(cd "$(dirname "$0")" && pwd)
flags="-std=c++20 -O2 -ffp-contract=off -I$here/../../src"
obj=$(mktemp -d)
g++ $flags -c "$here/compare.cpp" -o "$obj/compare.o"
g++ $flags -mavx2 -c "$here/compare_avx2.cpp" -o "$obj/compare_avx2.o"
g++ $flags -mavx512f -c "$here/compare_avx512.cpp" -o "$obj/compare_avx512.o"
g++ "$obj"/*.o -o /tmp/vmath_compare -lsleef -lhwy
rm -r "$obj"
/tmp/vmath_compare
