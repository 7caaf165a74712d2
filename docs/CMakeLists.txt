# docs/: man pages (gzip -9n, as Debian ships them), the documents and the example configuration.
find_program(GZIP_PROGRAM gzip REQUIRED)
set(man_out ${CMAKE_CURRENT_BINARY_DIR}/man)
foreach(page spancald.8 spancal.1)
  string(REGEX REPLACE ".*\\.([0-9])$" "\\1" section ${page})
  add_custom_command(OUTPUT ${man_out}/${page}.gz
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${man_out}
                     COMMAND ${GZIP_PROGRAM} -9nc ${CMAKE_CURRENT_SOURCE_DIR}/man/${page} > ${man_out}/${page}.gz
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/man/${page}
                     COMMENT "man page ${page}")
  list(APPEND man_pages ${man_out}/${page}.gz)
  install(FILES ${man_out}/${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()
add_custom_target(spancal_man ALL DEPENDS ${man_pages})

set(doc_dir ${CMAKE_INSTALL_DOCDIR})  # share/doc/spancal
install(FILES ${PROJECT_SOURCE_DIR}/README.md install.md daemon.md acquire.md output-format.md
              session-format.md conventions.md report.md
        DESTINATION ${doc_dir})
install(FILES examples/spancald.toml DESTINATION ${doc_dir}/examples)
install(FILES examples/cam1.yaml examples/cam2.yaml examples/cam3.yaml DESTINATION ${doc_dir}/examples)
