#pragma once
// Umbrella header for the fixed-point layer: types, approximations and LUTs.
#include "fixedpoint/approx.hpp"
#include "fixedpoint/fixed.hpp"
#include "fixedpoint/lut.hpp"
#include "fixedpoint/saturate.hpp"
