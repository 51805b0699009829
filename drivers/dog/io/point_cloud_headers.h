// Checks of point-cloud file headers, made before PCL reads a file. PCL 1.13's readers trust
// what a header declares: on some malformed files they crash, use freed memory, or allocate the
// memory a declared count needs before finding the data short (a 235-byte PLY file declared
// 1.8 billion vertices). Each check reads the header the way PCL does, and refuses whatever
// PCL would mishandle, so that a bad file gets a clear error and nothing else.
#pragma once

#include <string>

namespace trajlib::dog {

/// What is wrong with the PCD file at `path` for PCL's reader, or "" when PCL may read it:
/// known keywords only; FIELDS, SIZE, TYPE and COUNT consistent; a DATA line; at least one
/// point; no blank line of white space before DATA (PCL ends the header there and reads the
/// data through a null pointer); no header line right after DATA (PCL reads on past DATA,
/// skipping empty lines, comments and VERSION lines, and takes the first line that starts with
/// a header keyword as the header's again: a FIELDS line among binary data made it use freed
/// memory); for binary data, a file long enough to hold its points.
std::string CheckPcdHeader(const std::string& path);

/// What is wrong with the PLY file at `path` for PCL's reader, or "" when PCL may read it:
/// `ply` first, a format, known keywords and property types only, an end_header, and data long
/// enough for every element's declared count (at its smallest: two characters per property of
/// a text file, the property's bytes in a binary one, a list's count alone), so that reading
/// the file never allocates more than about twice the file's size.
std::string CheckPlyHeader(const std::string& path);

}  // namespace trajlib::dog
