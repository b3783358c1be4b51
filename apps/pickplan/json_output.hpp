#pragma once
// The JSON pieces every command writes the same way (pickplan/db/json_pieces.hpp).
#include "pickplan/db/json_pieces.hpp"

namespace pickplan::cli {

using db::contacts_json;
using db::json_or_text;
using db::link_names;
using db::number_or_null;
using db::pose_json;
using db::vec_json;
using db::xyz_json;

}  // namespace pickplan::cli
