-- wrk script: every connection alternates status polls and point-buffer fetches
-- (scan 0, every 4th point), as many viewers would.
local paths = { "/api/status", "/api/scans/0/points?stride=4", "/api/scans", "/api/trajectory" }
local i = 0
request = function()
  i = i + 1
  return wrk.format("GET", paths[(i % #paths) + 1])
end
