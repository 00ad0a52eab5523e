// SPDX-License-Identifier: MIT
#pragma once
// The C sources of src/io/dsp/, embedded at build time (cmake/EmbedDspSources.cmake).

namespace pneutune::detail {

extern const char* const kDspHeaderTemplate;  ///< src/io/dsp/pneutune_controller.h
extern const char* const kDspSourceTemplate;  ///< src/io/dsp/pneutune_controller.c

}  // namespace pneutune::detail
