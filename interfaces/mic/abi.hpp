// The plugin ABI version. Bump MIC_PLUGIN_ABI_VERSION (and open a new inline
// namespace) whenever any type in interfaces/ changes layout or a virtual
// function is added, removed or reordered: the loader refuses plugins built
// against another value before it touches anything else in them.
#pragma once

#define MIC_PLUGIN_ABI_VERSION 1u

// Every public type lives in mic::v1, reached as mic::. A future v2 can sit
// beside it so that mismatched plugins fail to link instead of misbehaving.
#define MIC_ABI_NAMESPACE_BEGIN inline namespace v1 {
#define MIC_ABI_NAMESPACE_END }
