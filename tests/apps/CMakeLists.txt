slf_add_test(apps SOURCES test_cli.cpp DEPS slf::slf nlohmann_json::nlohmann_json)
add_dependencies(test_apps slf)
