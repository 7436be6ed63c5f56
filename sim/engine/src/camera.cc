#include "jolt/sim/camera.h"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace jolt::sim {

CameraIntrinsics intrinsicsFromFovy(double fovy_deg, int width, int height) {
  CameraIntrinsics k;
  const double fovy = fovy_deg * M_PI / 180.0;
  k.fy = (height / 2.0) / std::tan(fovy / 2.0);
  k.fx = k.fy;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return k;
}

CameraPose opticalPose(const mjModel* m, const mjData* d, int camera_id) {
  (void)m;
  CameraPose pose;
  const double* p = d->cam_xpos + 3 * camera_id;
  const double* r = d->cam_xmat + 9 * camera_id;  // row-major, columns = camera axes in world
  for (int k = 0; k < 3; ++k) pose.position[k] = p[k];
  // Flip the y and z columns: optical y = -MuJoCo y, optical z = -MuJoCo z.
  double optical[9];
  for (int row = 0; row < 3; ++row) {
    optical[3 * row + 0] = r[3 * row + 0];
    optical[3 * row + 1] = -r[3 * row + 1];
    optical[3 * row + 2] = -r[3 * row + 2];
  }
  double quat[4];
  mju_mat2Quat(quat, optical);
  for (int k = 0; k < 4; ++k) pose.orientation[k] = quat[k];
  return pose;
}

struct CameraRenderer::Impl {
  mjModel* model = nullptr;
  OSMesaContext context = nullptr;
  std::vector<unsigned char> gl_buffer;
  mjvScene scene;
  mjvOption option;
  mjrContext render_context;
  int max_width = 0, max_height = 0;
};

CameraRenderer::CameraRenderer(const mjModel* model, int max_width, int max_height)
    : impl_(std::make_unique<Impl>()) {
  if (max_width < 1 || max_width > 4096 || max_height < 1 || max_height > 4096) {
    throw std::invalid_argument("camera size " + std::to_string(max_width) + "x" +
                                std::to_string(max_height) + " must be within 1..4096");
  }
  Impl& s = *impl_;
  s.max_width = max_width;
  s.max_height = max_height;
  s.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!s.context) throw std::runtime_error("OSMesaCreateContextExt failed (no CPU GL renderer?)");
  s.gl_buffer.resize(static_cast<size_t>(max_width) * max_height * 4);
  if (!OSMesaMakeCurrent(s.context, s.gl_buffer.data(), GL_UNSIGNED_BYTE, max_width, max_height)) {
    OSMesaDestroyContext(s.context);
    throw std::runtime_error("OSMesaMakeCurrent failed for a " + std::to_string(max_width) + "x" +
                             std::to_string(max_height) + " buffer");
  }
  s.model = mj_copyModel(nullptr, model);
  // The offscreen framebuffer must hold the largest image requested.
  s.model->vis.global.offwidth = std::max(s.model->vis.global.offwidth, max_width);
  s.model->vis.global.offheight = std::max(s.model->vis.global.offheight, max_height);
  mjv_defaultOption(&s.option);
  mjv_defaultScene(&s.scene);
  mjv_makeScene(s.model, &s.scene, 2000);
  mjr_defaultContext(&s.render_context);
  mjr_makeContext(s.model, &s.render_context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &s.render_context);
  if (s.render_context.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&s.render_context);
    mjv_freeScene(&s.scene);
    mj_deleteModel(s.model);
    OSMesaDestroyContext(s.context);
    throw std::runtime_error("MuJoCo offscreen framebuffer is not supported by this GL context");
  }
}

CameraRenderer::~CameraRenderer() {
  Impl& s = *impl_;
  mjr_freeContext(&s.render_context);
  mjv_freeScene(&s.scene);
  mj_deleteModel(s.model);
  OSMesaDestroyContext(s.context);
}

int CameraRenderer::cameraId(const std::string& name) const {
  const int id = mj_name2id(impl_->model, mjOBJ_CAMERA, name.c_str());
  if (id < 0) {
    std::string known;
    for (int c = 0; c < impl_->model->ncam; ++c) {
      const char* cam = mj_id2name(impl_->model, mjOBJ_CAMERA, c);
      known += std::string(known.empty() ? "" : ", ") + (cam ? cam : "?");
    }
    throw std::invalid_argument("camera '" + name + "' is not in the scene (cameras: " +
                                (known.empty() ? "none" : known) + ")");
  }
  return id;
}

CameraImage CameraRenderer::render(mjData* d, int camera_id, int width, int height, int64_t utime) {
  Impl& s = *impl_;
  if (camera_id < 0 || camera_id >= s.model->ncam) {
    throw std::invalid_argument("camera id " + std::to_string(camera_id) + " out of range");
  }
  if (width < 1 || width > s.max_width || height < 1 || height > s.max_height) {
    throw std::invalid_argument("image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " exceeds the renderer's " +
                                std::to_string(s.max_width) + "x" + std::to_string(s.max_height));
  }
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FIXED;
  camera.fixedcamid = camera_id;
  mjv_updateScene(s.model, d, &s.option, nullptr, &camera, mjCAT_ALL, &s.scene);
  const mjrRect viewport = {0, 0, width, height};
  mjr_render(viewport, &s.scene, &s.render_context);

  CameraImage image;
  image.camera_name = mj_id2name(s.model, mjOBJ_CAMERA, camera_id);
  image.utime = utime;
  image.width = width;
  image.height = height;
  image.intrinsics = intrinsicsFromFovy(s.model->cam_fovy[camera_id], width, height);
  image.pose = opticalPose(s.model, d, camera_id);
  std::vector<uint8_t> bottom_up(static_cast<size_t>(width) * height * 3);
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &s.render_context);
  image.rgb.resize(bottom_up.size());
  const size_t row = static_cast<size_t>(width) * 3;
  for (int y = 0; y < height; ++y) {
    std::memcpy(image.rgb.data() + y * row, bottom_up.data() + (height - 1 - y) * row, row);
  }
  return image;
}

}  // namespace jolt::sim
