#include "catalog/svg_png.hpp"

#include <cairo.h>
#include <librsvg/rsvg.h>

#include <cmath>
#include <memory>
#include <stdexcept>

namespace granary::server {

namespace {

struct GObjectUnref {
    void operator()(void* p) const { g_object_unref(p); }
};
struct SurfaceDestroy {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDestroy {
    void operator()(cairo_t* c) const { cairo_destroy(c); }
};

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

}  // namespace

std::string png_from_svg(const std::string& svg, double scale) {
    if (!(scale > 0.0 && scale <= 8.0)) throw std::invalid_argument("png scale must be in (0, 8]");
    GError* error = nullptr;
    std::unique_ptr<RsvgHandle, GObjectUnref> handle(
        rsvg_handle_new_from_data(reinterpret_cast<const guint8*>(svg.data()), svg.size(), &error));
    if (!handle) {
        std::string what = error ? error->message : "unknown error";
        if (error) g_error_free(error);
        throw std::runtime_error("cannot read the SVG: " + what);
    }
    gdouble width = 0, height = 0;
    if (!rsvg_handle_get_intrinsic_size_in_pixels(handle.get(), &width, &height) || !(width > 0 && height > 0))
        throw std::runtime_error("the SVG has no size in pixels");
    const int w = static_cast<int>(std::ceil(width * scale)), h = static_cast<int>(std::ceil(height * scale));
    std::unique_ptr<cairo_surface_t, SurfaceDestroy> surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h));
    std::unique_ptr<cairo_t, ContextDestroy> cr(cairo_create(surface.get()));
    RsvgRectangle viewport{0.0, 0.0, static_cast<double>(w), static_cast<double>(h)};
    if (!rsvg_handle_render_document(handle.get(), cr.get(), &viewport, &error)) {
        std::string what = error ? error->message : "unknown error";
        if (error) g_error_free(error);
        throw std::runtime_error("cannot render the SVG: " + what);
    }
    std::string png;
    if (cairo_surface_write_to_png_stream(surface.get(), append_to_string, &png) != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error("cannot encode the PNG");
    return png;
}

}  // namespace granary::server
