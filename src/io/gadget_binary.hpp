// Gadget format 1 and 2, one file: a 256-byte header record, then the blocks
// POS VEL ID MASS U RHO HSML [POT] [ACCE] as Fortran unformatted records (a 4-byte length
// before and after each). Format 2 puts an 8-byte label record ("POS ", next-block size)
// before each block and before the header ("HEAD"). Blocks with no particles are absent,
// as Gadget-2 writes them.
#pragma once

#include <memory>
#include <string>

#include "io/gadget_file.hpp"

namespace gcturb::io {

// Reads only the header (first record); throws gcturb::Error naming the file on a bad marker.
GadgetHeader read_gadget_binary_header(const std::string& path, int format);

// Reads and checks one whole file. Floats may be 4 or 8 bytes and IDs 4 or 8 bytes (told
// apart by record length, block by block); big-endian files are byte-swapped.
GadgetFile read_gadget_binary(const std::string& path, int format);

// Opens `path` for a file of `header` and `layout` written in pieces (the caller handles the
// temporary name); little-endian. Throws when a block would not fit a 4-byte record marker.
std::unique_ptr<GadgetFileWriter> open_gadget_binary(const std::string& path, int format, const GadgetHeader& header,
                                                     const BlockLayout& layout);
// Writes `f` to `path` in one piece.
void write_gadget_binary(const std::string& path, int format, const GadgetFile& f);

}  // namespace gcturb::io
