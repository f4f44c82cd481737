#pragma once

// The options classes of the Python module: one per options struct of the library, each
// built from keyword arguments or a dict through the same strict YAML readers the CLI uses
// (so a Python error names the field as the CLI does), and written back as the YAML section
// the CLI reads (python/src/options.cc).

#include "python/src/bindings.h"

namespace oat::python {

/// `value` as options of type T: a T object of this module (copied), a dict of its fields or
/// None (the defaults), with `overrides`' keys read over it. Throws oat::Error naming the
/// field of an unknown key, a wrong type or an invalid value.
template <typename T>
T ToOptions(py::handle value, const py::dict& overrides = py::dict());

}  // namespace oat::python
