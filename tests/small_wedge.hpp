#pragma once
// The small split-bottom wedge the tests share: split_bottom::small_wedge(), the example's cell
// scaled down to a few hundred particles.

#include "../examples/split_bottom.hpp"

using split_bottom::small_wedge;
