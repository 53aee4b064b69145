# docs.readme_walkthrough: runs the README's walk-through (every ```sh block after a
# "<!-- walkthrough -->" line, in order) in a scratch folder whose build/ and tests/ are links to
# this build and the source's tests/, and checks what it made. Skipped without gnuplot.
add_test(NAME docs.readme_walkthrough
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_readme_walkthrough.sh ${PROJECT_SOURCE_DIR}/README.md
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/tests ${CMAKE_CURRENT_BINARY_DIR}/walkthrough)
set_tests_properties(docs.readme_walkthrough PROPERTIES LABELS docs SKIP_RETURN_CODE 77 TIMEOUT 600)
