# Writes the man page (cmake -P): help2man on `lipmotion --help`, with a COMMANDS section holding
# every command's own --help, the commands listed by the program itself (`completion commands`).
# -DPROGRAM=… -DHELP2MAN=… -DVERSION=… -DOUTPUT=…
execute_process(COMMAND ${PROGRAM} completion commands OUTPUT_VARIABLE commands RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "${PROGRAM} completion commands failed")
endif()
string(REPLACE "\n" ";" commands "${commands}")
set(section "[COMMANDS]\n")
foreach(command IN LISTS commands)
  if(command STREQUAL "")
    continue()
  endif()
  string(REPLACE " " ";" words "${command}")
  execute_process(COMMAND ${PROGRAM} ${words} --help OUTPUT_VARIABLE help RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "${PROGRAM} ${command} --help failed")
  endif()
  # roff: a backslash is \e, a minus (options' dashes) \-, and a line may not start with a
  # control character.
  string(REPLACE "\\" "\\e" help "${help}")
  string(REPLACE "-" "\\-" help "${help}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" help "${help}")
  string(APPEND section ".SS \"lipmotion ${command}\"\n.nf\n${help}.fi\n")
endforeach()
get_filename_component(folder ${OUTPUT} DIRECTORY)
file(WRITE ${folder}/lipmotion.h2m "${section}")
execute_process(
  COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1 --version-string=${VERSION}
          "--name=learns how a person's face moves when they speak, and animates it"
          --include=${folder}/lipmotion.h2m --output=${OUTPUT} ${PROGRAM}
  RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "help2man failed on ${PROGRAM}")
endif()
