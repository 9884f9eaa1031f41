# Embeds templates/*.in into the generator as string literals, so that pfgen needs no
# files at run time. Invoked as a script: cmake -DSOURCE_DIR=... -DOUTPUT=... -P templates.cmake
file(READ "${SOURCE_DIR}/templates/controller.hpp.in" header)
file(READ "${SOURCE_DIR}/templates/controller.cpp.in" source)
file(WRITE "${OUTPUT}.tmp"
  "// Generated from templates/ at build time.\n#pragma once\nnamespace pfgen::templates {\n"
  "inline constexpr const char* kHeader = R\"pfgen_template(${header})pfgen_template\";\n"
  "inline constexpr const char* kSource = R\"pfgen_template(${source})pfgen_template\";\n"
  "}  // namespace pfgen::templates\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
