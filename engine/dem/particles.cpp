#include "dem/particles.hpp"

#include <numbers>

#include "dem/huge_page_array.hpp"
#include "dem/soa_arrays.hpp"

namespace granary::dem {

std::int64_t ParticleStore::add(const Vec3& x, const Vec3& v, double radius_m, int type_index,
                                double density_kg_m3) {
    const double m = density_kg_m3 * (4.0 / 3.0) * std::numbers::pi * radius_m * radius_m * radius_m;
    position.push_back(x);
    velocity.push_back(v);
    angular_velocity.push_back(Vec3::Zero());
    force.push_back(Vec3::Zero());
    torque.push_back(Vec3::Zero());
    radius.push_back(radius_m);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * radius_m * radius_m));
    type.push_back(type_index);
    id.push_back(next_id);
    clump.push_back(-1);
    member.push_back(0);
    return next_id++;
}

std::int64_t ParticleStore::add_member(const Vec3& x, const Vec3& v, double radius_m, int type_index,
                                       double mass_kg, std::int32_t clump_index, std::int32_t member_index) {
    const std::int64_t new_id = add(x, v, radius_m, type_index, 1.0);
    mass.back() = mass_kg;
    inv_mass.back() = 0.0;     // moved by its clump
    inv_inertia.back() = 0.0;
    clump.back() = clump_index;
    member.back() = member_index;
    return new_id;
}

namespace {
// Storage for one element of any of the arrays (Vec3 the widest).
struct Vec3Storage {
    alignas(Vec3) unsigned char bytes[sizeof(Vec3)];
};
static_assert(sizeof(Vec3) >= sizeof(double) && sizeof(Vec3) >= sizeof(std::int64_t));

template <class F>
void for_each_array(ParticleStore& p, F&& f) {
    f(p.position); f(p.velocity); f(p.angular_velocity); f(p.force); f(p.torque);
    f(p.radius); f(p.mass); f(p.inv_mass); f(p.inv_inertia); f(p.type); f(p.id);
    f(p.clump); f(p.member);
}
}  // namespace

void ParticleStore::permute(const std::vector<std::int32_t>& order) {
    // One scratch for every array, sized for the widest element (a Vec3); mapped from 128 KB
    // (huge_page_array.hpp) and given back after.
    HugePageArray<Vec3Storage> scratch(order.size());
    for_each_array(*this, [&](auto& a) { apply_order(a, order, scratch.get()); });
}

void ParticleStore::remove_flagged(const std::vector<char>& flag) {
    for_each_array(*this, [&](auto& a) { drop_flagged(a, flag); });
}

void ParticleStore::transfer(Archive& ar) {
    ar.transfer(next_id);
    for_each_array(*this, [&](auto& a) { ar.transfer(a); });
}

double ParticleStore::kinetic_energy() const {
    double e = 0.0;
    for (std::size_t i = 0; i < size(); ++i)
        if (!is_member(i))
            e += 0.5 * mass[i] * velocity[i].squaredNorm() +
                 0.5 / inv_inertia[i] * angular_velocity[i].squaredNorm();
    return e;
}

double ParticleStore::total_mass() const {
    double m = 0.0;
    for (double mi : mass) m += mi;
    return m;
}

}  // namespace granary::dem
