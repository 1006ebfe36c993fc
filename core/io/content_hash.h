// Content hashes: the dedupe key of an upload (see FindContentRequest in
// proto/motiondb.proto). Server and clients compute the same rule here.
#ifndef MOTIONDB_CORE_IO_CONTENT_HASH_H_
#define MOTIONDB_CORE_IO_CONTENT_HASH_H_

#include <string>

namespace motiondb {

// SHA-256 of `bytes` as 64 lowercase hex digits.
std::string ContentHash(const std::string& bytes);

// The content hash of a file upload: SHA-256 of the file's bytes, or of the
// ASF skeleton's bytes followed by the file's (AMC) bytes when `asf` is not
// empty.
std::string UploadContentHash(const std::string& file_bytes,
                              const std::string& asf);

// The hash catalogs before schema version 5 stored: FNV-1a 64 as 16 hex
// digits, over the same bytes as ContentHash / UploadContentHash. Used only
// to recognise content stored then; it is not collision resistant.
std::string LegacyContentHash(const std::string& bytes);
std::string LegacyUploadContentHash(const std::string& file_bytes,
                                    const std::string& asf);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_CONTENT_HASH_H_
