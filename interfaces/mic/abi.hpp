// The plugin ABI version. Bump MIC_PLUGIN_ABI_VERSION (and open a new inline
// namespace) whenever any type in interfaces/ changes layout or a virtual
// function is added, removed or reordered: the loader refuses plugins built
// against another value before it touches anything else in them.
//
// History: 1 = the first contract; 2 = observations without annotated names
// (mic::Annotations), a structured W (mic::Goal, mic::Step), capabilities as
// descriptor data (mic::Capability), max_actions()/model_dir() in the context;
// 3 = token counts, cost and seconds on mic::LmCompletion and mic::PromptRecord
// (LM token accounting).
#pragma once

#define MIC_PLUGIN_ABI_VERSION 3u

// Every public type lives in mic::v3, reached as mic::. A plugin built
// against v2 names mic::v2 symbols and fails to link or is refused by the
// loader instead of misbehaving.
#define MIC_ABI_NAMESPACE_BEGIN inline namespace v3 {
#define MIC_ABI_NAMESPACE_END }
