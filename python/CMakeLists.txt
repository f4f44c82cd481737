# The Python package `oat` (docs/python.md): the pybind11 module oat._oat over the library,
# and python/package/oat/__init__.py. In the build tree it is the folder python/ of the
# build (PYTHONPATH=<build>/python); `cmake --install` puts it in OAT_PYTHON_INSTALL_DIR.

# Debian's interpreter, which has numpy, scipy and pytest: the `python3` on PATH may be
# another one (docs/building.md).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(OAT_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the package oat, relative to the prefix")

set(package_dir ${PROJECT_BINARY_DIR}/python/oat)
pybind11_add_module(oat_python MODULE NO_EXTRAS src/module.cc src/options.cc src/trajectory.cc
                    src/planning.cc src/sensing.cc src/experiment.cc)
target_link_libraries(oat_python PRIVATE oat::experiment oat::estimation oat::sim
                                         oat::sensor oat::planning oat::objective
                                         oat::observability oat::trajectory oat_build_flags)
# The module is compiled as the library is (-O3): at -O1 the linker kept the module's slower
# copies of the library's inline functions, and the metric cost 60 % more from Python than
# from C++ (docs/python.md, "Overhead").
# The library's calls within the module bind at link time (-Bsymbolic), as in an executable,
# not through the PLT: otherwise the metric costs 10-20 % more from Python than from C++.
target_link_options(oat_python PRIVATE -Wl,-Bsymbolic)
set_target_properties(oat_python PROPERTIES OUTPUT_NAME _oat LIBRARY_OUTPUT_DIRECTORY ${package_dir}
                                            CXX_VISIBILITY_PRESET hidden
                                            UNITY_BUILD OFF)
oat_use_precompiled_headers(oat_python oat_pch)
configure_file(package/oat/__init__.py ${package_dir}/__init__.py COPYONLY)
install(TARGETS oat_python LIBRARY DESTINATION ${OAT_PYTHON_INSTALL_DIR}/oat)
install(FILES package/oat/__init__.py DESTINATION ${OAT_PYTHON_INSTALL_DIR}/oat)

# oat.study, the analysis of a study directory (pure Python; docs/experiment_statistics.md),
# which `oat experiment` runs as `python3 -m oat.study` from this folder or the installed one.
set(oat_study_modules __init__ __main__ analysis estimator figures files paired paper_figures
                      plotting prediction procedures report results spearman summary targets
                      time_offset)
foreach(module IN LISTS oat_study_modules)
  configure_file(package/oat/study/${module}.py ${package_dir}/study/${module}.py COPYONLY)
  install(FILES package/oat/study/${module}.py DESTINATION ${OAT_PYTHON_INSTALL_DIR}/oat/study)
endforeach()

if(OAT_BUILD_TESTS)
  # pytest (Debian python3-pytest) against the build tree's package and the CLI beside it.
  add_test(NAME python_bindings_test
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   --ignore=${CMAKE_CURRENT_SOURCE_DIR}/tests/study ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # oat.study on fabricated directories with known answers (scipy, statsmodels, matplotlib):
  # power, null p-values, bootstrap coverage, Holm, Wilson, the n < 5 rule, end to end; and
  # the paper's figures with their warnings and errors.
  add_test(NAME study_statistics_test
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/study)
  add_test(NAME study_paper_figures_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/study/paper_figures_test.sh)
  # The commands of README.md and docs/python.md, read from the files and run as written, on
  # this build's `oat` and package (apps/oat/docs_commands_test.py lists what it does not
  # run and why; about 60 s).
  add_test(NAME docs_commands_test
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/apps/oat/docs_commands_test.py
                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE:oat> ${PROJECT_BINARY_DIR}/python)
  set_tests_properties(python_bindings_test study_statistics_test study_paper_figures_test
                       docs_commands_test PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;OAT_CLI=$<TARGET_FILE:oat>;OAT_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                       COST 1000)
endif()
