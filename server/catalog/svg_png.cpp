#include "catalog/svg_png.hpp"

#include <cairo.h>
#include <dlfcn.h>
#include <librsvg/rsvg.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace granary::server {

namespace {

// librsvg, and cairo and glib through it, are loaded at the first rendering, not when a program
// starts: mapped, their tree of some forty libraries is about 11 MB of resident memory, in every
// process that links the service, the one running a thesis-scale job (`granary run`) included,
// which never renders. Only the functions below are looked up.
struct Rsvg {
    decltype(&rsvg_handle_new_from_data) handle_new_from_data;
    decltype(&rsvg_handle_get_intrinsic_size_in_pixels) handle_get_intrinsic_size_in_pixels;
    decltype(&rsvg_handle_render_document) handle_render_document;
    decltype(&g_object_unref) object_unref;
    decltype(&g_error_free) error_free;
    decltype(&cairo_image_surface_create) image_surface_create;
    decltype(&cairo_create) create;
    decltype(&cairo_surface_write_to_png_stream) surface_write_to_png_stream;
    decltype(&cairo_surface_destroy) surface_destroy;
    decltype(&cairo_destroy) destroy;
};

constexpr const char* kLibrary = "librsvg-2.so.2";

template <class F>
void look_up(void* library, const char* name, F& f) {
    f = reinterpret_cast<F>(dlsym(library, name));  // searches librsvg's dependencies too
    if (!f) throw std::runtime_error(std::string("PNG rendering: ") + kLibrary + " has no " + name);
}

const Rsvg& rsvg() {
    static std::once_flag once;
    static Rsvg r;
    static std::string failure;
    std::call_once(once, [] {
        try {
            void* library = dlopen(kLibrary, RTLD_NOW | RTLD_LOCAL);  // kept for the process's life
            if (!library) throw std::runtime_error(std::string("PNG rendering needs ") + kLibrary + ": " + dlerror());
            look_up(library, "rsvg_handle_new_from_data", r.handle_new_from_data);
            look_up(library, "rsvg_handle_get_intrinsic_size_in_pixels", r.handle_get_intrinsic_size_in_pixels);
            look_up(library, "rsvg_handle_render_document", r.handle_render_document);
            look_up(library, "g_object_unref", r.object_unref);
            look_up(library, "g_error_free", r.error_free);
            look_up(library, "cairo_image_surface_create", r.image_surface_create);
            look_up(library, "cairo_create", r.create);
            look_up(library, "cairo_surface_write_to_png_stream", r.surface_write_to_png_stream);
            look_up(library, "cairo_surface_destroy", r.surface_destroy);
            look_up(library, "cairo_destroy", r.destroy);
        } catch (const std::exception& e) {
            failure = e.what();
        }
    });
    if (!failure.empty()) throw std::runtime_error(failure);
    return r;
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

// The GError's message, freed.
std::string message_of(const Rsvg& lib, GError* error) {
    std::string what = error ? error->message : "unknown error";
    if (error) lib.error_free(error);
    return what;
}

}  // namespace

std::string png_from_svg(const std::string& svg, double scale) {
    if (!(scale > 0.0 && scale <= 8.0)) throw std::invalid_argument("png scale must be in (0, 8]");
    const Rsvg& lib = rsvg();
    GError* error = nullptr;
    auto unref = [&lib](RsvgHandle* h) { lib.object_unref(h); };
    std::unique_ptr<RsvgHandle, decltype(unref)> handle(
        lib.handle_new_from_data(reinterpret_cast<const guint8*>(svg.data()), svg.size(), &error), unref);
    if (!handle) throw std::runtime_error("cannot read the SVG: " + message_of(lib, error));
    gdouble width = 0, height = 0;
    if (!lib.handle_get_intrinsic_size_in_pixels(handle.get(), &width, &height) || !(width > 0 && height > 0))
        throw std::runtime_error("the SVG has no size in pixels");
    const int w = static_cast<int>(std::ceil(width * scale)), h = static_cast<int>(std::ceil(height * scale));
    auto destroy_surface = [&lib](cairo_surface_t* s) { lib.surface_destroy(s); };
    std::unique_ptr<cairo_surface_t, decltype(destroy_surface)> surface(lib.image_surface_create(CAIRO_FORMAT_ARGB32, w, h),
                                                                        destroy_surface);
    auto destroy_context = [&lib](cairo_t* c) { lib.destroy(c); };
    std::unique_ptr<cairo_t, decltype(destroy_context)> cr(lib.create(surface.get()), destroy_context);
    RsvgRectangle viewport{0.0, 0.0, static_cast<double>(w), static_cast<double>(h)};
    if (!lib.handle_render_document(handle.get(), cr.get(), &viewport, &error))
        throw std::runtime_error("cannot render the SVG: " + message_of(lib, error));
    std::string png;
    if (lib.surface_write_to_png_stream(surface.get(), append_to_string, &png) != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error("cannot encode the PNG");
    return png;
}

}  // namespace granary::server
