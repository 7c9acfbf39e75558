# The volumeoptics-render executable as a shell runs it: exit codes, messages on stderr,
# the files it writes. cmake -DTOOL=<program> -DDATA=<test data dir> -P TestProgram.cmake
function(expect code stderr_regex)
  execute_process(COMMAND "${TOOL}" ${ARGN}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if (NOT rc STREQUAL "${code}")
    message(FATAL_ERROR "volumeoptics-render ${ARGN}: exit ${rc}, expected ${code}\n${out}${err}")
  endif ()
  if (NOT "${err}" MATCHES "${stderr_regex}")
    message(FATAL_ERROR "volumeoptics-render ${ARGN}: stderr does not match '${stderr_regex}':\n${err}")
  endif ()
  set(last_out "${out}" PARENT_SCOPE)
endfunction()

expect(0 "^$" --help)
if (NOT last_out MATCHES "Exit codes: 0 success; 1 usage error")
  message(FATAL_ERROR "--help does not document the exit codes:\n${last_out}")
endif ()
expect(0 "^$" --version)
if (NOT last_out MATCHES "^volumeoptics-render \\(VolumeOptics\\) [0-9]+\\.[0-9]+")
  message(FATAL_ERROR "--version: ${last_out}")
endif ()
expect(1 "--size" "${DATA}/blob.vti" --size 0x0 --out "${DATA}/p.png")
expect(1 "unknown option '--bogus'" --bogus)
expect(2 "missing.vti.*No such file" "${DATA}/missing.vti" --out "${DATA}/p.png")
expect(2 "unknown volume format" "${DATA}/blob.raw" --out "${DATA}/p.png")

file(REMOVE "${DATA}/program.png" "${DATA}/program.vti")
expect(0 "" "${DATA}/blob.vti" --out "${DATA}/program.png" --float-out "${DATA}/program.vti"
  --size 32x24 --preset hot --no-progress)
foreach (f program.png program.vti)
  file(SIZE "${DATA}/${f}" size)
  if (size LESS 100)
    message(FATAL_ERROR "${f}: ${size} bytes")
  endif ()
endforeach ()
# PNG signature: the file is a PNG.
file(READ "${DATA}/program.png" sig LIMIT 8 HEX)
if (NOT sig STREQUAL "89504e470d0a1a0a")
  message(FATAL_ERROR "program.png is not a PNG (starts ${sig})")
endif ()
# --progress draws the bar on stderr: for the float image from the ray caster's ProgressEvent,
expect(0 "float image \\[#+\\] 100%" "${DATA}/blob.vti" --float-out "${DATA}/program.vti" --size 8x8 --progress)
# ... and for the PNG, from the mapper's VolumeMapperRenderProgressEvent.
expect(0 "image \\[#+\\] 100%" "${DATA}/blob.vti" --out "${DATA}/program.png" --size 8x8 --progress)
# Without --progress and with stderr not a terminal (here a pipe): no bar.
expect(0 "^$" "${DATA}/blob.vti" --out "${DATA}/program.png" --size 8x8)
