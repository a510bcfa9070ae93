#pragma once
// place/: vocabulary tree, bag-of-words database, place recognizer.

#include "subslam/place/bow_database.hpp"
#include "subslam/place/bow_place_recognizer.hpp"
#include "subslam/place/bow_vector.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/place/place_recognizer.hpp"
#include "subslam/place/vocabulary.hpp"
