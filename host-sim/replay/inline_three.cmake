# cmake -DTEMPLATE=template.html -DTHREE=three.cjs -DOUT=replay_template.html -P inline_three.cmake
# The replay page's template with three.js (its CommonJS build) put in place of the marker
# /*__THREE_CJS__*/; the page wraps it in a function that gives it `module` and `exports`.
file(READ ${TEMPLATE} page)
file(READ ${THREE} three)
string(FIND "${page}" "/*__THREE_CJS__*/" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${TEMPLATE}: no /*__THREE_CJS__*/ marker")
endif()
string(FIND "${three}" "</script" bad)
if(NOT bad EQUAL -1)
  message(FATAL_ERROR "${THREE} contains '</script': it cannot be inlined in a <script> element")
endif()
string(REPLACE "/*__THREE_CJS__*/" "${three}" page "${page}")
file(WRITE ${OUT}.part "${page}")
file(RENAME ${OUT}.part ${OUT})
