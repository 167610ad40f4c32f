slf_add_test(apps SOURCES test_cli.cpp test_cli_material.cpp test_bad_input.cpp test_file_watcher.cpp test_full_disk.cpp DEPS slf::slf slf::scene nlohmann_json::nlohmann_json)
add_dependencies(test_apps slf)
