# Spectral ruleset for api/openapi.yaml (run by scripts/lint-openapi.sh with
# --fail-severity=warn, so every warning fails the lint).
extends:
  - spectral:oas
rules:
  # Clients (drc, generated SDKs, contract tests) and Prism's logs name
  # operations by operationId; a missing or duplicated one is a real defect.
  operation-operationId: error
  operation-operationId-unique: error
  operation-tags: error
  operation-description: error
  # Examples are the documentation users copy; an invalid one is a bug.
  oas3-valid-media-example: error
  oas3-valid-schema-example: error

  drc-operation-summary:
    description: Every operation has a one-line summary (shown by docs and in test reports).
    severity: error
    given: "$.paths[*][get,put,post,delete,patch]"
    then:
      field: summary
      function: truthy

  drc-problem-json-errors:
    description: 4xx and 5xx responses are application/problem+json (RFC 9457) and nothing else.
    message: "{{path}}: error responses must be application/problem+json only"
    severity: error
    given: "$.components.responses[*].content"
    then:
      function: schema
      functionOptions:
        schema:
          type: object
          required: [application/problem+json]
          additionalProperties: false
          properties:
            application/problem+json:
              type: object

  drc-error-responses-are-shared:
    description: >-
      4xx/5xx responses of operations are $refs to components/responses, so
      that every error has one shape (and the problem+json rule above sees it).
    severity: error
    given: "$.paths[*][get,put,post,delete,patch].responses[?(@property >= '400' && @property <= '599')]"
    resolved: false
    then:
      field: $ref
      function: truthy

  drc-v1-is-authenticated:
    description: Every /v1 operation requires the bearer token (only /healthz, /readyz, /metrics are open).
    severity: error
    given: "$.paths[?(@property.startsWith('/v1/'))][get,put,post,delete,patch]"
    then:
      - field: security
        function: falsy
      - field: responses.401
        function: truthy

  drc-request-body-examples:
    description: Every request body has at least one example.
    severity: error
    given: "$.paths[*][post,put,patch].requestBody.content[*]"
    then:
      field: examples
      function: truthy

  drc-success-response-examples:
    description: Every 2xx response with a body has at least one example.
    severity: error
    given: "$.paths[*][get,put,post,delete,patch].responses[?(@property.startsWith('2'))].content[*]"
    then:
      field: examples
      function: truthy

  drc-strict-objects:
    description: >-
      Object schemas with properties are strict (additionalProperties: false),
      as the JSON codec rejects unknown fields.
    severity: error
    given: "$.components.schemas..[?(@ && @.type === 'object' && @.properties)]"
    then:
      function: schema
      functionOptions:
        schema:
          type: object
          required: [additionalProperties]
          properties:
            additionalProperties:
              const: false

  # The API docs (/docs) show these descriptions as the only explanation of a
  # field, so every one says what it is and its unit or dimensions. The rule
  # runs on the unresolved document: a property that is a bare $ref to a
  # shared schema must still say what it means here (a sibling description
  # or allOf + description). Nested properties count too (inside items,
  # allOf, oneOf and inline objects); only the subschemas of if/then/else/not
  # are exempt, since they restate conditions on properties described beside
  # them rather than declare fields.
  drc-property-description:
    description: Every property of every schema has a description (what it is, its unit or dimensions).
    message: "{{path}}: a schema property needs a description saying what it is and its unit"
    severity: error
    resolved: false
    given:
      - "$.components.schemas..[?(@property === 'properties' && !@path.includes(\"['if']\") && !@path.includes(\"['then']\") && !@path.includes(\"['else']\") && !@path.includes(\"['not']\"))][*]"
      - "$.paths..schema..[?(@property === 'properties' && !@path.includes(\"['if']\") && !@path.includes(\"['then']\") && !@path.includes(\"['else']\") && !@path.includes(\"['not']\"))][*]"
    then:
      field: description
      function: truthy

  drc-schema-description:
    description: Every named schema says what it is (the docs list them on their own).
    severity: error
    resolved: false
    given: "$.components.schemas[*]"
    then:
      field: description
      function: truthy

  drc-parameter-description:
    description: Every parameter says what it is and its unit.
    severity: error
    given:
      - "$.components.parameters[*]"
      - "$.paths[*].parameters[*]"
      - "$.paths[*][get,put,post,delete,patch].parameters[*]"
    then:
      field: description
      function: truthy

  drc-header-description:
    description: Every response header says what it is and its unit.
    severity: error
    given:
      - "$.components.headers[*]"
      - "$.paths[*][get,put,post,delete,patch].responses[*].headers[*]"
    then:
      field: description
      function: truthy
