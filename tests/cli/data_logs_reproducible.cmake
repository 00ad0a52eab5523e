# The shipped logs in data/logs/ are reproduced bit for bit by their documented command
# (data/logs/regenerate.cmake). If the model's numerics change on purpose, regenerate them with
# `./setup.sh logs` and commit the new files.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} -DTUNE=${TUNE} -DSRC=${SRC} -DOUT=${WORK}
                        -P ${SRC}/data/logs/regenerate.cmake RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "regenerate.cmake failed: ${err}")
endif()
file(GLOB shipped ${SRC}/data/logs/*.csv)
list(LENGTH shipped n)
if(n LESS 4)
  message(FATAL_ERROR "expected at least 4 shipped logs in data/logs, found ${n}")
endif()
foreach(f ${shipped})
  get_filename_component(name ${f} NAME)
  if(NOT EXISTS ${WORK}/${name})
    message(FATAL_ERROR "${name} is shipped but regenerate.cmake does not make it")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${f} ${WORK}/${name} RESULT_VARIABLE same)
  if(NOT same EQUAL 0)
    message(FATAL_ERROR "data/logs/${name} differs from its regeneration (${WORK}/${name}): "
                        "the model or simulate changed; run ./setup.sh logs and commit")
  endif()
endforeach()
message(STATUS "${n} shipped logs reproduced bit for bit")
