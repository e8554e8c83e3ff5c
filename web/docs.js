// /docs: Swagger UI on drcd's own contract, /v1/openapi.yaml. drcd with
// tokens serves it only with a token: asked for once (the web view's form),
// kept in this tab, and sent on every call of "Try it out" too.

import { apiText, authHeaders } from './api.js';

await apiText('/v1/openapi.yaml');  // asks for the token when drcd needs one
const ui = SwaggerUIBundle({
  url: '/v1/openapi.yaml',
  dom_id: '#swagger-ui',
  deepLinking: true,
  docExpansion: 'list',
  defaultModelsExpandDepth: 1,
  validatorUrl: null,  // no calls to a public validator
  onComplete() {
    // "Try it out" calls this drcd first, whatever address the contract names.
    const spec = ui.specSelectors.specJson().toJS();
    const here = { url: window.location.origin, description: 'This drcd (the one serving this page)' };
    spec.servers = [here, ...(spec.servers || []).filter((s) => s.url !== here.url)];
    ui.specActions.updateJsonSpec(spec);
    ui.oas3Actions.setSelectedServer(here.url);
  },
  requestInterceptor(request) {
    const { Authorization } = authHeaders();
    if (Authorization && !request.headers.Authorization) request.headers.Authorization = Authorization;
    return request;
  },
});
window.drcSwaggerUi = ui;
