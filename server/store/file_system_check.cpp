#include "store/file_system_check.hpp"

#include <sys/vfs.h>

#include <filesystem>
#include <stdexcept>

namespace granary::server {

FileSystemClass classify_file_system(unsigned long f_type) {
    switch (f_type) {
        case 0x6969: return {FileSystemKind::network, "NFS"};
        case 0xFF534D42: return {FileSystemKind::network, "CIFS"};
        case 0x517B: return {FileSystemKind::network, "SMB"};
        case 0xFE534D42: return {FileSystemKind::network, "SMB2"};
        case 0x5346414F: return {FileSystemKind::network, "AFS"};
        case 0x6B414653: return {FileSystemKind::network, "kAFS"};
        case 0x01021997: return {FileSystemKind::network, "9P"};
        case 0x00C36400: return {FileSystemKind::network, "Ceph"};
        case 0x0BD00BD0: return {FileSystemKind::network, "Lustre"};
        case 0x47504653: return {FileSystemKind::network, "GPFS"};
        case 0x20030528: return {FileSystemKind::network, "OrangeFS"};
        case 0x19830326: return {FileSystemKind::network, "BeeGFS"};
        case 0x564C: return {FileSystemKind::network, "NCP"};
        case 0x7461636F: return {FileSystemKind::network, "OCFS2"};
        case 0x01161970: return {FileSystemKind::network, "GFS2"};
        case 0x65735546: return {FileSystemKind::unknown, "FUSE"};
        default: return {FileSystemKind::local, ""};
    }
}

std::optional<unsigned long> file_system_type_of(const std::string& db_path) {
    std::filesystem::path folder = std::filesystem::absolute(db_path).parent_path();
    struct statfs info {};
    if (statfs(folder.c_str(), &info) != 0) return std::nullopt;
    return static_cast<unsigned long>(info.f_type);
}

void check_database_file_system(const std::string& db_path, const std::function<void(const std::string&)>& warn,
                                const std::function<std::optional<unsigned long>(const std::string&)>& type_of) {
    std::optional<unsigned long> type = type_of(db_path);
    if (!type) return;   // no folder yet: SQLite will say so when it opens the file
    const FileSystemClass fs = classify_file_system(*type);
    if (fs.kind == FileSystemKind::network)
        throw std::runtime_error("database " + db_path + " is on a network file system (" + fs.name +
                                 "): SQLite is not safe there (unreliable locks, WAL needs one machine); put it on "
                                 "a local disk of the machine that runs granary-server");
    if (fs.kind == FileSystemKind::unknown && warn)
        warn("database " + db_path + " is on a " + fs.name +
             " file system; if that is a network file system (sshfs, GlusterFS), SQLite is not safe there: "
             "use a local disk");
}

}  // namespace granary::server
