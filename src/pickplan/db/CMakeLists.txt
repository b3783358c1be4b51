find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PostgreSQL REQUIRED)
pickplan_module(db
  SOURCES grasp_db.cpp build.cpp acronym.cpp graspit.cpp export.cpp json_pieces.cpp stored_hands.cpp plan_run.cpp detail/moveit_grasp.cpp detail/output_file.cpp detail/codec.cpp detail/file_checks.cpp detail/sqlite.cpp detail/postgres.cpp detail/sha256.cpp
  PUBLIC_DEPS pickplan::grasp
  PRIVATE_DEPS SQLite::SQLite3 PostgreSQL::PostgreSQL OpenSSL::Crypto nlohmann_json::nlohmann_json HDF5::HDF5 tinyxml2::tinyxml2)
