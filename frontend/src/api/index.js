export { ApiError, apiErrorFromBody, getCookie, request, toQuery } from './http.js';
export { FramesFormatError, encodeFrames, parseFrames } from './frames.js';
export { getFrames, getTake, getTakeGaps, listTakes, uploadTake } from './takes.js';
export { cancelJob, createJob, getJob, getJobPlots, listJobs, listJobTypes, listModels, retryJob } from './jobs.js';
export {
  annotationEafUrl,
  annotationExportUrl,
  createAnnotation,
  createSegment,
  deleteAnnotation,
  deleteSegment,
  getAgreement,
  getMe,
  importAnnotations,
  importEaf,
  listAnnotations,
  listPanels,
  listSegments,
  updateAnnotation,
  updateSegment,
} from './annotations.js';
export { deleteTakeVideo, getTakeVideo, updateTakeVideo, uploadTakeVideo } from './video.js';
export {
  closeSurvey,
  createSurvey,
  getSurvey,
  getSurveyAnalysis,
  listSurveys,
  nextQuestion,
  postResponse,
  surveyAnalysisUrl,
  surveyExportUrl,
  surveyPlayUrl,
} from './surveys.js';
export { closePanel, createPanel, deletePanel, listExperts } from './panels.js';
export { getDashboard } from './dashboard.js';
export { getSpine } from './spine.js';
export { getEffortPreview, getEffortSuggestions } from './effort.js';
