export { ApiError, getCookie, request, toQuery } from './http.js';
export { FramesFormatError, encodeFrames, parseFrames } from './frames.js';
export { getFrames, getTake, listTakes } from './takes.js';
export { cancelJob, createJob, getJob, getJobPlots, listJobs, listJobTypes, listModels, retryJob } from './jobs.js';
