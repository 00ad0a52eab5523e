# SPDX-License-Identifier: MIT
# The header of `pneutune-tune export` is what the firmware can build from alone: for shipped gains
# and plant files it compiles as C99 with cc -std=c99 -Wall -Wextra -pedantic -Wundef -Werror, a
# C program uses every switch in #if (-Wundef: a missing switch is an error, not a silent 0) and
# checks each constant against the JSON it came from — the gains file, the plant file of the model
# copy, the sample period of the tuning section or of --dt. Tolerances follow from the literals:
# values copied from a file are written with the shortest digits that read back to the same double,
# so they must be equal; converted ones (h_d in Hz to rad/s, mm/s^2 to m/s^2, eps = 1e-3*v_zero)
# may differ from the C computation by the rounding of one product, 1e-15 relative (4.5 ulp).
# With --float every value must be the float nearest the JSON's double (exactly; one float ulp,
# FLT_EPSILON relative, for the converted ones) and the constants must be float-sized.
# Reports SKIPPED (ctest: skipped) when no C compiler is found.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P export_header_c99.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "export_header_c99.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
if(DEFINED ENV{CC} AND NOT "$ENV{CC}" STREQUAL "")
  find_program(CC NAMES "$ENV{CC}")
endif()
if(NOT CC)
  find_program(CC NAMES cc gcc clang)
endif()
if(NOT CC)
  message(STATUS "SKIPPED: no C compiler found (cc, gcc, clang or $CC)")
  return()
endif()

# Inputs the shipped files do not cover: h_d in Hz with a tuning section that states the sample
# period (as `optimize` writes it), and a model copy with an ideal valve (T_air = 0).
file(READ "${SRC}/data/gains/default-ppc-smc.json" j)
string(JSON j SET "${j}" gains h_d "50.0")
string(JSON j SET "${j}" gains h_d_unit "\"Hz\"")
string(JSON j SET "${j}" tuning "{\"experiment\": {\"dt_s\": 0.0002}}")
file(WRITE "${WORK}/tuned-hz-ppc-smc.json" "${j}")
file(READ "${SRC}/data/plants/paper-table2.json" j)
string(JSON j SET "${j}" valve T_air "0.0")
file(WRITE "${WORK}/ideal-valve-plant.json" "${j}")

set(gains_dir "${SRC}/data/gains")
set(plant_dir "${SRC}/data/plants")
# name | gains | plant (- = none) | expected DT | extra flags (, separated)
set(cases
    "default|${gains_dir}/default-ppc-smc.json|${plant_dir}/paper-table2.json|1e-4|"
    "default-float|${gains_dir}/default-ppc-smc.json|${plant_dir}/paper-table2.json|1e-4|--float"
    "table2-mm-lab|${gains_dir}/paper-table2-ppc-smc.json|${plant_dir}/lab-stage-true.json|1e-4|"
    "tuned-hz-ideal|${WORK}/tuned-hz-ppc-smc.json|${WORK}/ideal-valve-plant.json|0.0002|"
    "tuned-hz-dt-float|${WORK}/tuned-hz-ppc-smc.json|${WORK}/ideal-valve-plant.json|5e-05|--dt,5e-05,--float"
    "pi-d|${gains_dir}/start-pi-d.json|${plant_dir}/paper-table2.json|1e-4|"
    "pi-d-float|${gains_dir}/start-pi-d.json|${plant_dir}/lab-stage-true.json|1e-4|--float"
    "pdd2-no-model|${gains_dir}/start-pdd2.json|-|1e-4|")

set(prefix PNEUTUNE_)

# Appends one expected constant: kind flag (want 0/1), exact (want = a C expression of the JSON's
# number) or derived (a C expression computed from the JSON's numbers).
macro(expect kind macro want)
  list(APPEND names "${prefix}${macro}")
  list(APPEND kinds "${kind}")
  list(APPEND wants "${want}")
endmacro()

foreach(case IN LISTS cases)
  string(REPLACE "|" ";" fields "${case}")
  list(GET fields 0 name)
  list(GET fields 1 gains)
  list(GET fields 2 plant)
  list(GET fields 3 want_dt)
  list(LENGTH fields nf)
  set(extra "")
  if(nf GREATER 4)
    list(GET fields 4 extra)
    string(REPLACE "," ";" extra "${extra}")
  endif()
  set(single 0)
  if("--float" IN_LIST extra)
    set(single 1)
  endif()
  set(plant_args "")
  if(NOT plant STREQUAL "-")
    set(plant_args --plant "${plant}")
  endif()
  execute_process(COMMAND "${TUNE}" export --gains "${gains}" ${plant_args} --header "${WORK}/${name}.h" ${extra}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}: export failed (${rc}): ${out}${err}")
  endif()
  if(name STREQUAL "tuned-hz-dt-float" AND NOT err MATCHES "--dt 5e-05 s differs from the 2e-04 s the gains were tuned at")
    message(FATAL_ERROR "${name}: no warning that --dt differs from the tuned sample period: ${err}")
  endif()

  # The expected constants, from the JSON files.
  set(names "")
  set(kinds "")
  set(wants "")
  file(READ "${gains}" gj)
  string(JSON controller GET "${gj}" controller)
  string(JSON g GET "${gj}" gains)
  set(has_model 1)
  if(plant STREQUAL "-")
    set(has_model 0)
  endif()
  expect(flag SINGLE_PRECISION ${single})
  expect(flag HAS_MODEL ${has_model})
  if(NOT controller STREQUAL "pdd2")
    string(JSON aw ERROR_VARIABLE no_aw GET "${g}" anti_windup)
    set(want_aw 1)
    if(NOT no_aw STREQUAL "NOTFOUND" AND NOT aw)
      set(want_aw 0)
    endif()
    expect(flag ANTI_WINDUP ${want_aw})
    string(JSON t_lpf GET "${g}" T_LPF)
    set(filtered 0)
    if(t_lpf GREATER 0)
      set(filtered 1)
    endif()
    expect(flag FILTERED ${filtered})
  endif()
  if(has_model)
    file(READ "${plant}" pj)
    string(JSON t_air GET "${pj}" valve T_air)
    set(ideal 0)
    if(t_air EQUAL 0)
      set(ideal 1)
    endif()
    expect(flag MODEL_VALVE_IDEAL ${ideal})
  endif()
  expect(exact DT "${want_dt}")
  set(accel_unit "m/s^2")
  set(h_d_unit "rad/s")
  string(JSON u ERROR_VARIABLE none GET "${g}" accel_unit)
  if(none STREQUAL "NOTFOUND")
    set(accel_unit "${u}")
  endif()
  string(JSON u ERROR_VARIABLE none GET "${g}" h_d_unit)
  if(none STREQUAL "NOTFOUND")
    set(h_d_unit "${u}")
  endif()
  string(JSON n LENGTH "${g}")
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    string(JSON key MEMBER "${g}" ${i})
    string(JSON type TYPE "${g}" "${key}")
    if(NOT type STREQUAL "NUMBER")
      continue()  # reading options (accel_unit, h_d_unit) and anti_windup, checked above
    endif()
    string(JSON v GET "${g}" "${key}")
    string(TOUPPER "${key}" macro)
    if(key STREQUAL "h_d" AND h_d_unit STREQUAL "Hz")
      expect(derived ${macro} "2.0 * 3.14159265358979323846 * (${v})")
    elseif(key STREQUAL "rdd_max" AND accel_unit STREQUAL "mm/s^2")
      expect(derived ${macro} "(${v}) * 1e-3")
    else()
      expect(exact ${macro} "${v}")
    endif()
  endforeach()
  if(controller STREQUAL "ppc-smc")
    if(accel_unit STREQUAL "mm/s^2")
      expect(exact REACH "1e-3")  # the "+1" of eq. (40), in the file's mm/s^2
    else()
      expect(exact REACH "1.0")
    endif()
    expect(exact H_CLAMP_FRACTION "1e-4")  # kPpcClampFraction of control/ppc_smc.h
  endif()
  if(has_model)
    foreach(group stage valve friction)
      string(JSON grp GET "${pj}" ${group})
      string(JSON n LENGTH "${grp}")
      math(EXPR last "${n} - 1")
      foreach(i RANGE ${last})
        string(JSON key MEMBER "${grp}" ${i})
        string(JSON v GET "${grp}" "${key}")
        string(TOUPPER "${key}" macro)
        expect(exact MODEL_${macro} "${v}")
      endforeach()
    endforeach()
    string(JSON v_zero GET "${pj}" friction v_zero)
    expect(derived MODEL_ABS_EPS "1e-3 * (${v_zero})")  # kAbsEpsFraction of model/lugre_film_friction.h
  endif()

  # Every constant the header defines is expected, and none is missing (a missing one would not
  # compile below).
  file(STRINGS "${WORK}/${name}.h" defines REGEX "^#define ${prefix}[A-Z0-9_]+ ")
  set(defined "")
  foreach(line IN LISTS defines)
    string(REGEX REPLACE "^#define (${prefix}[A-Z0-9_]+) .*" "\\1" m "${line}")
    if(m STREQUAL "${prefix}CONTROLLER" OR m MATCHES "^${prefix}CONTROLLER_")
      continue()
    endif()
    list(APPEND defined "${m}")
    if(NOT m IN_LIST names)
      message(FATAL_ERROR "${name}.h defines ${m}, which the test does not know where it comes from")
    endif()
  endforeach()
  list(LENGTH names n_expected)
  list(LENGTH defined n_defined)
  if(NOT n_expected EQUAL n_defined)
    message(FATAL_ERROR "${name}.h defines ${n_defined} constants, expected ${n_expected}: ${defined}")
  endif()

  string(TOUPPER "${controller}" kind_macro)
  string(REPLACE "-" "_" kind_macro "${kind_macro}")
  set(body "")
  math(EXPR last "${n_expected} - 1")
  foreach(i RANGE ${last})
    list(GET names ${i} m)
    list(GET kinds ${i} k)
    list(GET wants ${i} w)
    if(k STREQUAL "flag")
      string(APPEND body "#if ${m}\n  check_flag(\"${m}\", 1, ${m}, sizeof(${m}), ${w});\n"
                         "#else\n  check_flag(\"${m}\", 0, ${m}, sizeof(${m}), ${w});\n#endif\n")
    else()
      set(tol "0.0")
      if(k STREQUAL "derived")
        set(tol "DERIVED_TOL")
      endif()
      string(APPEND body "  check_real(\"${m}\", (double)${m}, sizeof(${m}), NEAREST((double)(${w})), ${tol});\n")
    endif()
  endforeach()
  file(WRITE "${WORK}/${name}.c" "/* Generated by export_header_c99.cmake from ${gains} and ${plant}. */
#include <float.h>
#include <stdio.h>
#include <string.h>
#include \"${name}.h\"
#include \"${name}.h\" /* the include guard makes a second include a no-op */

#if PNEUTUNE_SINGLE_PRECISION
#define REAL_SIZE sizeof(float)
#define NEAREST(x) ((double)(float)(x))
#define DERIVED_TOL ((double)FLT_EPSILON)
#else
#define REAL_SIZE sizeof(double)
#define NEAREST(x) (x)
#define DERIVED_TOL 1e-15
#endif

static int checked = 0, failures = 0;

static void check_real(const char *name, double got, size_t size, double want, double rel_tol) {
  double d = got - want, a = want < 0.0 ? -want : want;
  ++checked;
  if (d < 0.0) d = -d;
  if (size != REAL_SIZE) {
    printf(\"FAIL %s: sizeof %u, expected %u\\n\", name, (unsigned)size, (unsigned)REAL_SIZE);
    ++failures;
  }
  if (!(d <= rel_tol * a)) {
    printf(\"FAIL %s = %.17g, the JSON gives %.17g (relative tolerance %g)\\n\", name, got, want, rel_tol);
    ++failures;
  }
}

static void check_flag(const char *name, int in_if, int value, size_t size, int want) {
  ++checked;
  if (size != sizeof(int) || in_if != want || value != want) {
    printf(\"FAIL %s: #if reads %d, value %d (sizeof %u), the JSON gives %d\\n\", name, in_if, value,
           (unsigned)size, want);
    ++failures;
  }
}

int main(void) {
#if !PNEUTUNE_CONTROLLER_${kind_macro}
  ++failures;
#endif
  if (strcmp(PNEUTUNE_CONTROLLER, \"${controller}\") != 0) ++failures;
${body}  printf(\"checked %d constants, %d failures\\n\", checked, failures);
  return failures == 0 ? 0 : 1;
}
")
  execute_process(COMMAND "${CC}" -std=c99 -Wall -Wextra -pedantic -Wundef -Werror "${name}.c" -o "${name}.exe"
                  WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}.h does not compile as C99 (-Wall -Wextra -pedantic -Wundef -Werror): ${out}${err}")
  endif()
  execute_process(COMMAND "${WORK}/${name}.exe" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "checked ${n_expected} constants, 0 failures")
    message(FATAL_ERROR "${name}: the constants of ${name}.h differ from ${gains} / ${plant}:\n${out}${err}")
  endif()
  string(STRIP "${out}" out)
  message(STATUS "${name}: ${out}")
endforeach()
