#include "vservo/vision/image_files.hpp"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include "image_codec_backend.hpp"
#include "vservo/core/error.hpp"

namespace vservo {

namespace {

constexpr const char* kPluginFile = "libvservo_image_codecs.so";

std::atomic<bool> g_loaded{false};

/// A function of this library whose address dladdr() maps to the library's own file.
void anchor() {}

/// The plugin next to this library (build tree: build/src; installed: the library directory),
/// else wherever the dynamic loader finds it. Loaded once, never unloaded.
const detail::ImageCodecBackend& backend() {
  static const detail::ImageCodecBackend* const codecs = [] {
    // scripts/test-memcheck.sh switches them off: valgrind cannot run the codecs' load-time code
    // on every CPU, so a test under memcheck that reaches them must fail on every machine alike.
    if (const char* v = std::getenv("VSERVO_IMAGE_CODECS"); v != nullptr && std::string_view(v) == "off")
      throw ImageCodecsUnavailable(std::string("the image codecs are switched off (VSERVO_IMAGE_CODECS=off), so no image file "
                                               "or video can be read or written; unset it to load ") + kPluginFile);
    std::string reasons;
    Dl_info self{};
    std::vector<std::string> candidates;
    if (dladdr(reinterpret_cast<void*>(&anchor), &self) != 0 && self.dli_fname != nullptr)
      candidates.push_back((std::filesystem::path(self.dli_fname).parent_path() / kPluginFile).string());
    candidates.emplace_back(kPluginFile);
    for (const std::string& c : candidates) {
      dlerror();
      void* handle = dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) {
        const char* why = dlerror();
        reasons += (reasons.empty() ? "" : "; ") + c + ": " + (why != nullptr ? why : "not loaded");
        continue;
      }
      using Entry = const detail::ImageCodecBackend* (*)();
      auto entry = reinterpret_cast<Entry>(dlsym(handle, VSERVO_IMAGE_CODECS_ENTRY));
      if (entry == nullptr) {
        reasons += (reasons.empty() ? "" : "; ") + c + ": no " + VSERVO_IMAGE_CODECS_ENTRY + " in it (a plugin from another version?)";
        dlclose(handle);
        continue;
      }
      g_loaded.store(true);
      return entry();
    }
    throw ImageCodecsUnavailable(std::string("the image codecs (") + kPluginFile +
                             ", installed next to libvservo_vision) cannot be loaded, so no image file or video can be read "
                             "or written: " + reasons + " (reinstall vservo, or rebuild the target vservo_image_codecs)");
  }();
  return *codecs;
}

}  // namespace

bool imageCodecsLoaded() { return g_loaded.load(); }

cv::Mat readImageFile(const std::string& path, bool grey) {
  const detail::ImageCodecBackend& codecs = backend();
  try {
    return codecs.read(path, grey);
  } catch (const cv::Exception&) {
    return {};
  }
}

std::vector<unsigned char> encodePng(const cv::Mat& image) {
  const detail::ImageCodecBackend& codecs = backend();
  if (image.empty()) throw InvalidArgument("encodePng: the image is empty");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw InvalidArgument("encodePng: PNG holds 8- or 16-bit pixels, not OpenCV depth " + std::to_string(image.depth()));
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)
    throw InvalidArgument("encodePng: PNG holds 1, 3 or 4 channels, not " + std::to_string(image.channels()));
  std::vector<unsigned char> out;
  bool ok = false;
  try {
    ok = codecs.encode(".png", image, out);
  } catch (const cv::Exception& e) {
    throw InvalidArgument(std::string("encodePng: ") + e.what());
  }
  if (!ok) throw InvalidArgument("encodePng: OpenCV could not encode the image as PNG");
  return out;
}

// ------------------------------------------------------------------ video reader

VideoReader::VideoReader() = default;
VideoReader::~VideoReader() = default;

bool VideoReader::openFile(const std::string& path) {
  if (!impl_) impl_ = backend().videoReader();
  try {
    return impl_->openFile(path);
  } catch (const cv::Exception&) {
    return false;
  }
}
bool VideoReader::openCamera(int index) {
  if (!impl_) impl_ = backend().videoReader();
  try {
    return impl_->openCamera(index);
  } catch (const cv::Exception&) {
    return false;
  }
}
bool VideoReader::isOpened() const { return impl_ && impl_->isOpened(); }
bool VideoReader::grab() {
  if (!impl_) return false;
  try {
    return impl_->grab();
  } catch (const cv::Exception&) {
    return false;
  }
}
bool VideoReader::read(cv::Mat& image) {
  if (!impl_) return false;
  try {
    return impl_->read(image);
  } catch (const cv::Exception&) {
    return false;
  }
}
double VideoReader::get(VideoProperty property) const {
  if (!impl_) return 0.0;
  try {
    return impl_->get(property);
  } catch (const cv::Exception&) {
    return 0.0;
  }
}
bool VideoReader::set(VideoProperty property, double value) {
  if (!impl_) return false;
  try {
    return impl_->set(property, value);
  } catch (const cv::Exception&) {
    return false;
  }
}

// ------------------------------------------------------------------ video writer

VideoWriter::VideoWriter() = default;
VideoWriter::~VideoWriter() {
  try {
    release();
  } catch (const cv::Exception&) {
    // Nothing more to do for a file that cannot be finished; a destructor does not throw.
  }
}

bool VideoWriter::openMjpg(const std::string& path, double fps, int width, int height, bool colour) {
  if (!impl_) impl_ = backend().videoWriter();
  try {
    return impl_->openMjpg(path, fps, width, height, colour);
  } catch (const cv::Exception&) {
    return false;
  }
}
bool VideoWriter::isOpened() const { return impl_ && impl_->isOpened(); }
void VideoWriter::write(const cv::Mat& image) {
  if (impl_) impl_->write(image);
}
void VideoWriter::release() {
  if (impl_) impl_->release();
}

}  // namespace vservo
