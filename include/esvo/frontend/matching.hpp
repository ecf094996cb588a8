#pragma once
// The frontend's matching steps, in the order of the method: feature selection, stereo matching,
// temporal matching (with its sub-pixel refinement) and the circular check. Positions are rectified
// pixels; every loop runs in index order and ties keep the earlier candidate (deterministic).

#include "esvo/frontend/circular_check.hpp"
#include "esvo/frontend/feature_selector.hpp"
#include "esvo/frontend/features.hpp"
#include "esvo/frontend/stereo_matching.hpp"
#include "esvo/frontend/subpixel.hpp"
#include "esvo/frontend/temporal_matching.hpp"
