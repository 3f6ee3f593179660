# SPDX-License-Identifier: GPL-3.0-or-later
# Copies the add-on sources and the built library into ADDON_DIR and zips
# its parent folder so the archive's top folder is skinkit/.
file(REMOVE_RECURSE ${ADDON_DIR})
file(COPY ${SOURCE_DIR}/ DESTINATION ${ADDON_DIR}
  PATTERN "__pycache__" EXCLUDE
  PATTERN "*.pyc" EXCLUDE
  PATTERN "*.so" EXCLUDE)
file(COPY ${LIBRARY} DESTINATION ${ADDON_DIR}/native)
foreach(extra ${EXTRA_LIBRARIES})
  file(COPY ${extra} DESTINATION ${ADDON_DIR}/native)
endforeach()
get_filename_component(PARENT ${ADDON_DIR} DIRECTORY)
get_filename_component(NAME ${ADDON_DIR} NAME)
file(REMOVE ${ZIP})
execute_process(
  COMMAND ${CMAKE_COMMAND} -E tar cf ${ZIP} --format=zip ${NAME}
  WORKING_DIRECTORY ${PARENT}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "zipping the add-on failed: ${rc}")
endif()
