find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

oat_module(planning SOURCES ipopt_solver.cc plan_worker.cc planner.cc planning_problem.cc
           DEPS oat::objective oat::trajectory PRIVATE_DEPS PkgConfig::IPOPT)

oat_test(planning_test SOURCES planning_test.cc options_yaml_test.cc DEPS oat::planning)
oat_test(plan_worker_test SOURCES plan_worker_test.cc DEPS oat::planning)
oat_benchmark(planning_benchmark SOURCES planning_benchmark.cc DEPS oat::planning
              SMOKE_FILTER "BM_PlanMma/0|BM_PlanDeterministic/0")
