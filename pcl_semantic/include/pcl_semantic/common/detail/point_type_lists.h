#pragma once
/// \file point_type_lists.h
/// The one list of point types behind every explicit instantiation of pcl_semantic (and of the
/// PCL algorithms PCL's own libraries do not instantiate for PointXYZSemantic).
///
/// Boost.Preprocessor sequences, as PCL's PCL_XYZ_POINT_TYPES, used with PCL's PCL_INSTANTIATE /
/// PCL_INSTANTIATE_PRODUCT (pcl/impl/instantiate.hpp): in a source file for the `template class`
/// definitions, in the header for the matching `extern template class` declarations (a macro
/// PCL_INSTANTIATE_Extern<Name>). A program that uses another point type defines
/// PCL_NO_PRECOMPILE before including any PCL or pcl_semantic header, so the templates are
/// compiled in its own translation unit.

#include <pcl_semantic/common/point_types.h>

#include <pcl/impl/instantiate.hpp>

/// Point types of ours that PCL's libraries know nothing of.
#define PCL_SEMANTIC_OWN_POINT_TYPES (pcl_semantic::PointXYZSemantic)

/// Labelled point types (a `label` field): the forest, the semantic ICP, the classifier output.
#define PCL_SEMANTIC_LABELLED_POINT_TYPES (pcl_semantic::PointXYZSemantic)(pcl::PointXYZL)(pcl::PointXYZRGBL)

/// Point types with x, y, z that the approximate kd-tree is built on.
#define PCL_SEMANTIC_XYZ_POINT_TYPES (pcl::PointXYZ)PCL_SEMANTIC_LABELLED_POINT_TYPES

/// Input point types of the gradient classifier (raw scans, or labelled scans to relabel).
#define PCL_SEMANTIC_CLASSIFIER_INPUT_TYPES (pcl::PointXYZ)(pcl_semantic::PointXYZSemantic)
