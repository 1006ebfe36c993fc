#include "core/io/content_hash.h"

#include <openssl/evp.h>

#include <cstdint>
#include <cstdlib>
#include <memory>

namespace motiondb {
namespace {

std::string Hex(const unsigned char* bytes, size_t n) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * n, '0');
  for (size_t i = 0; i < n; ++i) {
    out[2 * i] = kHex[bytes[i] >> 4];
    out[2 * i + 1] = kHex[bytes[i] & 0xf];
  }
  return out;
}

// SHA-256 of a followed by b. The EVP calls fail only when OpenSSL cannot
// allocate or lacks SHA-256 altogether; a wrong hash would silently break
// deduplication, so that aborts.
std::string Sha256Hex(const std::string& a, const std::string& b) {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(),
                                                         EVP_MD_CTX_free);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (ctx == nullptr || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), a.data(), a.size()) != 1 ||
      EVP_DigestUpdate(ctx.get(), b.data(), b.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), digest, &size) != 1 || size != 32) {
    std::abort();
  }
  return Hex(digest, size);
}

std::string Fnv1a64Hex(const std::string& a, const std::string& b) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a 64-bit offset basis
  for (const std::string* s : {&a, &b}) {
    for (unsigned char c : *s) {
      h ^= c;
      h *= 1099511628211ull;  // FNV 64-bit prime
    }
  }
  unsigned char be[8];
  for (int i = 7; i >= 0; --i) {
    be[i] = static_cast<unsigned char>(h & 0xff);
    h >>= 8;
  }
  return Hex(be, sizeof(be));
}

}  // namespace

std::string ContentHash(const std::string& bytes) { return Sha256Hex(bytes, ""); }

std::string UploadContentHash(const std::string& file_bytes,
                              const std::string& asf) {
  return Sha256Hex(asf, file_bytes);
}

std::string LegacyContentHash(const std::string& bytes) {
  return Fnv1a64Hex(bytes, "");
}

std::string LegacyUploadContentHash(const std::string& file_bytes,
                                    const std::string& asf) {
  return Fnv1a64Hex(asf, file_bytes);
}

}  // namespace motiondb
