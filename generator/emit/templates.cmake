# Embeds templates/*.in into the generator as string literals, so that pfgen needs no
# files at run time. Invoked as a script: cmake -DSOURCE_DIR=... -DOUTPUT=... -P templates.cmake
set(text "// Generated from templates/ at build time.\n#pragma once\nnamespace pfgen::templates {\n")
foreach(pair "kHeader;controller.hpp.in" "kSource;controller.cpp.in"
             "kSelfTest;controller_test.cpp.in" "kRunnerGtest;test_runner_gtest.in"
             "kRunnerPlain;test_runner_plain.in" "kSplinePath;spline_path.inc")
  list(GET pair 0 name)
  list(GET pair 1 file)
  file(READ "${SOURCE_DIR}/templates/${file}" content)
  string(APPEND text
         "inline constexpr const char* ${name} = R\"pfgen_template(${content})pfgen_template\";\n")
endforeach()
string(APPEND text "}  // namespace pfgen::templates\n")
file(WRITE "${OUTPUT}.tmp" "${text}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
