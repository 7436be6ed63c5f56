# cmake -DBASE=panda.urdf -DPART=tray_on_panda.urdf.part -DNAME=panda_tray -DOUT=panda_tray.urdf
#       -P attach_urdf.cmake
# Writes OUT = BASE with the links and joints of PART inserted before its closing </robot> and
# the robot renamed NAME: a tool variant of a robot whose arm stays the base URDF's (one source of
# truth for kinematics and inertias; the tray, issue 19).
foreach(var BASE PART NAME OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "attach_urdf.cmake: -D${var}=... is required")
  endif()
endforeach()
file(READ ${BASE} base)
file(READ ${PART} part)
string(FIND "${base}" "</robot>" close REVERSE)
if(close EQUAL -1)
  message(FATAL_ERROR "attach_urdf.cmake: ${BASE} has no </robot>")
endif()
string(REGEX MATCH "<robot name=\"[^\"]*\">" root "${base}")
if(root STREQUAL "")
  message(FATAL_ERROR "attach_urdf.cmake: ${BASE} has no <robot name=\"...\"> element")
endif()
string(SUBSTRING "${base}" 0 ${close} head)
string(REPLACE "${root}" "<robot name=\"${NAME}\">" head "${head}")
file(WRITE ${OUT}.tmp "${head}${part}</robot>\n")
file(RENAME ${OUT}.tmp ${OUT})
