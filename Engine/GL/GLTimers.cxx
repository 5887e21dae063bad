// DarkSheet GL engine: see GLTimers.h.
#include "GLTimers.h"

namespace darksheet
{

void FrameTimer::Create()
{
  if (!this->Queries[0])
  {
    glGenQueries(2, this->Queries);
  }
}

void FrameTimer::Release()
{
  if (this->Queries[0])
  {
    glDeleteQueries(2, this->Queries);
  }
  this->Queries[0] = this->Queries[1] = 0;
  this->IsPending = false;
}

double FrameTimer::Read() const
{
  GLuint64 t0 = 0, t1 = 0;
  glGetQueryObjectui64v(this->Queries[0], GL_QUERY_RESULT, &t0);
  glGetQueryObjectui64v(this->Queries[1], GL_QUERY_RESULT, &t1);
  return static_cast<double>(t1 - t0) * 1e-6;
}

bool FrameTimer::Poll(double& milliSeconds)
{
  if (!this->IsPending)
  {
    return false;
  }
  GLint available = 0;
  glGetQueryObjectiv(this->Queries[1], GL_QUERY_RESULT_AVAILABLE, &available);
  if (!available)
  {
    return false;
  }
  milliSeconds = this->Read();
  this->IsPending = false;
  return true;
}

double FrameTimer::Wait()
{
  this->IsPending = false;
  return this->Read();
}

void FrameTimer::SetPending(bool pending, std::uint64_t frame)
{
  this->IsPending = pending;
  this->PendingFrame = frame;
}

void PassTimers::Create()
{
  if (!this->Queries[0])
  {
    glGenQueries(Boundaries, this->Queries);
  }
}

void PassTimers::Release()
{
  if (this->Queries[0])
  {
    glDeleteQueries(Boundaries, this->Queries);
  }
  for (GLuint& query : this->Queries)
  {
    query = 0;
  }
}

void PassTimers::Accumulate(bool first, double (&milliSeconds)[Boundaries - 1]) const
{
  GLuint64 t[Boundaries] = { 0, 0, 0, 0 };
  for (int i = 0; i < Boundaries; ++i)
  {
    glGetQueryObjectui64v(this->Queries[i], GL_QUERY_RESULT, &t[i]);
  }
  for (int pass = 0; pass < Boundaries - 1; ++pass)
  {
    const double ms = static_cast<double>(t[pass + 1] - t[pass]) * 1e-6;
    milliSeconds[pass] = (first ? 0.0 : milliSeconds[pass]) + ms;
  }
}

} // namespace darksheet
