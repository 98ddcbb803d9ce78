#pragma once
// SQLite on a network file system is not safe: its locks (POSIX advisory locks over NFS, CIFS...)
// are unreliable there, and WAL mode needs shared memory that only processes of one machine
// share, so two machines writing one database file over NFS corrupt it. granary-server and
// --db workers refuse a database file on a known network file system, and warn on FUSE (sshfs
// and GlusterFS are network, ntfs-3g is not: FUSE cannot tell).
#include <functional>
#include <optional>
#include <string>

namespace granary::server {

enum class FileSystemKind { local, network, unknown };

struct FileSystemClass {
    FileSystemKind kind = FileSystemKind::local;
    std::string name;   // "NFS", "CIFS", ...; empty for local ones
};

// From statfs(2)'s f_type (linux/magic.h).
FileSystemClass classify_file_system(unsigned long f_type);

// The file system of the folder that holds (or will hold) db_path. nullopt when statfs fails.
std::optional<unsigned long> file_system_type_of(const std::string& db_path);

// Throws std::runtime_error naming the file system when db_path is on a network one; calls warn
// for FUSE. type_of is file_system_type_of but for tests.
void check_database_file_system(const std::string& db_path, const std::function<void(const std::string&)>& warn,
                                const std::function<std::optional<unsigned long>(const std::string&)>& type_of =
                                    file_system_type_of);

}  // namespace granary::server
